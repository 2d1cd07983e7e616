#!/usr/bin/env bash
# screenshot_rrd.sh - take a real screenshot of the Rerun viewer showing a
# recording, on a headless machine with no GPU (Xvfb + Mesa lavapipe Vulkan).
#
# Usage:
#   docs/tools/screenshot_rrd.sh FILE.rrd OUT.png [seconds]
#
#   seconds  how long to let the viewer load and draw before the grab
#            (default 20; llvmpipe is slow, 10-30 s is typical)
#
# Optional environment variables:
#   SHOT_TIME=TIMELINE@N  before the grab, pause the viewer and move the time
#                         cursor to sequence index N on TIMELINE (e.g. step@18),
#                         through rerun.experimental.ViewerClient. Useful when
#                         the recording ends in a state with nothing to see
#                         (the viewer plays the file to its end and stops there).
#   SHOT_SIZE=WxH         window / virtual screen size (default 1600x1000)
#   RERUN=/path/to/rerun  viewer executable (default: <repo>/.venv/bin/rerun,
#                         then `rerun` on PATH)
#   PYTHON=/path/to/python  interpreter with rerun-sdk, for SHOT_TIME and picking
#                         a free port (default: the venv's python, then python3)
#   KEEP_LOGS=1           keep the temporary directory with the viewer/Xvfb logs
#
# Required Debian 12 packages (the script only assumes they are installed):
#   apt-get install -y xvfb x11-utils imagemagick mesa-vulkan-drivers libvulkan1 libxkbcommon-x11-0
#   (xvfb: virtual X server; x11-utils: xwininfo; imagemagick: `import`/`convert`;
#    mesa-vulkan-drivers: lavapipe, the software Vulkan driver; libvulkan1: the
#    Vulkan loader; libxkbcommon-x11-0: keyboard support for winit on X11)
#
# What is done, and why:
#   * Xvfb is started WITHOUT the Composite extension (-extension Composite).
#     The viewer asks for a transparent window, so when Composite is there it
#     gets a 32-bit ARGB visual and what it draws never reaches the screen:
#     the grab is all black. Without Composite there is no ARGB visual and the
#     window is an ordinary 24-bit one.
#   * WGPU_BACKEND=vulkan with VK_ICD_FILENAMES pointing at lavapipe. The GL
#     backend (llvmpipe) does NOT work with rerun 0.41: "Adapter does not
#     support drawing to texture format R32Float".
#   * The viewer gets its own free gRPC port (so it never attaches to, or
#     fights with, a viewer that is already running on 9876) and its own
#     process group, which is killed at the end together with Xvfb.
#   * The grab is the X root window (`import -window root`), i.e. what is
#     really on the (virtual) screen. The script fails if the PNG is all black.
set -euo pipefail

usage() { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[[ $# -ge 2 && $# -le 3 ]] || usage

RRD=$1
OUT=$2
WAIT=${3:-20}
SIZE=${SHOT_SIZE:-1600x1000}

[[ -f $RRD ]] || { echo "error: no such file: $RRD" >&2; exit 1; }
[[ $WAIT =~ ^[0-9]+$ ]] || { echo "error: seconds must be an integer" >&2; exit 2; }
[[ $SIZE =~ ^[0-9]+x[0-9]+$ ]] || { echo "error: SHOT_SIZE must look like 1600x1000" >&2; exit 2; }
RRD=$(readlink -f "$RRD")

for tool in Xvfb xwininfo import convert; do
    command -v "$tool" >/dev/null || { echo "error: '$tool' not found; see the apt-get line at the top of $0" >&2; exit 1; }
done

REPO=$(cd "$(dirname "$0")/../.." && pwd)
if [[ -z ${RERUN:-} ]]; then
    if [[ -x $REPO/.venv/bin/rerun ]]; then RERUN=$REPO/.venv/bin/rerun; else RERUN=$(command -v rerun || true); fi
fi
[[ -n $RERUN && -x $RERUN ]] || { echo "error: rerun viewer not found (set RERUN=...)" >&2; exit 1; }
if [[ -z ${PYTHON:-} ]]; then
    if [[ -x $REPO/.venv/bin/python ]]; then PYTHON=$REPO/.venv/bin/python; else PYTHON=python3; fi
fi
# The pip `rerun` is a python wrapper around the real binary (rerun_cli/rerun);
# run the binary directly so that it is our own child and gets reaped.
if head -c 200 "$RERUN" | grep -q python; then
    BIN=$("$PYTHON" -c 'import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), "rerun"))' 2>/dev/null || true)
    if [[ -n $BIN && -x $BIN ]]; then RERUN=$BIN; fi
fi

TMP=$(mktemp -d /tmp/screenshot_rrd.XXXXXX)
XVFB_PID=
VIEWER_PID=
cleanup() {
    local rc=$?
    if [[ -n $VIEWER_PID ]]; then
        # The viewer runs in its own session/process group (setsid), so that
        # anything it spawned goes too.
        kill -TERM -- "-$VIEWER_PID" 2>/dev/null || kill -TERM "$VIEWER_PID" 2>/dev/null || true
        for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$VIEWER_PID" 2>/dev/null || break; sleep 0.3; done
        kill -KILL -- "-$VIEWER_PID" 2>/dev/null || true
        wait "$VIEWER_PID" 2>/dev/null || true
    fi
    if [[ -n $XVFB_PID ]]; then
        kill -TERM "$XVFB_PID" 2>/dev/null || true
        wait "$XVFB_PID" 2>/dev/null || true
    fi
    if [[ $rc -ne 0 || -n ${KEEP_LOGS:-} ]]; then
        echo "logs kept in $TMP (viewer.err, xvfb.log)" >&2
    else
        rm -rf "$TMP"
    fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- virtual X server on a free display number -------------------------------
Xvfb -displayfd 1 -screen 0 "${SIZE}x24" -nolisten tcp -extension Composite \
    >"$TMP/display" 2>"$TMP/xvfb.log" &
XVFB_PID=$!
for _ in $(seq 100); do
    [[ -s $TMP/display ]] && break
    kill -0 "$XVFB_PID" 2>/dev/null || { echo "error: Xvfb died:" >&2; cat "$TMP/xvfb.log" >&2; exit 1; }
    sleep 0.1
done
[[ -s $TMP/display ]] || { echo "error: Xvfb did not start" >&2; exit 1; }
export DISPLAY=":$(head -n1 "$TMP/display")"
unset WAYLAND_DISPLAY

# --- viewer --------------------------------------------------------------------
PORT=$("$PYTHON" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
mkdir -m 700 "$TMP/xdg"
export XDG_RUNTIME_DIR=$TMP/xdg
export WGPU_BACKEND=vulkan
LVP=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
if [[ -z ${VK_ICD_FILENAMES:-} && -f $LVP ]]; then export VK_ICD_FILENAMES=$LVP; fi
export RUST_LOG=${RUST_LOG:-warn}

setsid "$RERUN" --port "$PORT" --window-size "$SIZE" "$RRD" \
    >"$TMP/viewer.out" 2>"$TMP/viewer.err" </dev/null &
VIEWER_PID=$!
echo "viewer pid $VIEWER_PID on $DISPLAY, gRPC port $PORT" >&2

# wait (max 60 s) for the viewer window to be mapped
for _ in $(seq 120); do
    if xwininfo -root -tree 2>/dev/null | grep -q '"Rerun"'; then break; fi
    kill -0 "$VIEWER_PID" 2>/dev/null || { echo "error: viewer exited:" >&2; tail -20 "$TMP/viewer.err" >&2; exit 1; }
    sleep 0.5
done
xwininfo -root -tree | grep -q '"Rerun"' || { echo "error: no viewer window after 60 s" >&2; tail -20 "$TMP/viewer.err" >&2; exit 1; }

sleep "$WAIT"
kill -0 "$VIEWER_PID" 2>/dev/null || { echo "error: viewer exited:" >&2; tail -20 "$TMP/viewer.err" >&2; exit 1; }

if [[ -n ${SHOT_TIME:-} ]]; then
    [[ $SHOT_TIME =~ ^([^@]+)@(-?[0-9]+)$ ]] || { echo "error: SHOT_TIME must look like step@18" >&2; exit 2; }
    timeout 60 "$PYTHON" - "$PORT" "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}" <<'EOF'
import sys
from rerun.experimental import ViewerClient
port, timeline, seq = sys.argv[1], sys.argv[2], int(sys.argv[3])
client = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
client.set_time(timeline, sequence=seq, play_state="paused")
EOF
    sleep 5
fi

# --- grab ----------------------------------------------------------------------
mkdir -p "$(dirname "$OUT")"
import -window root "$OUT"
MAX=$(convert "$OUT" -format '%[fx:maxima]' info:)
if [[ $MAX == 0 ]]; then
    echo "error: screenshot is completely black ($OUT); viewer log:" >&2
    grep -v Telemetry "$TMP/viewer.err" | tail -20 >&2
    exit 1
fi
if grep -q ' ERROR ' "$TMP/viewer.err"; then
    echo "warning: the viewer logged errors:" >&2
    grep ' ERROR ' "$TMP/viewer.err" | tail -5 >&2
fi
echo "wrote $OUT ($(convert "$OUT" -format '%wx%h' info:))" >&2
