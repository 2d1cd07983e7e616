"""Run independent items of work in-process, on this machine's cores, or on a Ray cluster.

``make_executor(kind)`` gives one of:

* ``local``: every item in this process, one after the other (the reference answers);
* ``process``: a pool of worker processes, one per core, for CPU-bound independent items;
* ``ray``: Ray tasks, on the cluster at ``ray_address`` (or ``RAY_ADDRESS``), else on a
  local Ray started for the command and sized to the machine.

``executor.map(fn, items)`` returns one :class:`Outcome` per item, in item order.
``fn`` must be a module-level function (it is sent to the workers by name) and its
result picklable. An exception in ``fn`` is that item's error (not retried: it would
happen again); a worker that dies under an item (killed, out of memory, segfault)
gets the item retried on a fresh worker up to ``retries`` times, then the item is
reported failed with the reason while the others complete. Ctrl-C stops and reaps
every worker before the ``KeyboardInterrupt`` reaches the caller.

Seeds travel with the items (see :func:`item_seed`), so an answer never depends on
which worker computed it. Workers return values; the driver alone writes files
(:func:`atomic_write_bytes`).
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
import pickle
import signal
import socket
import sys
import tempfile
import time
from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_ready
from pathlib import Path
from typing import Any, Callable, Sequence

from agile_core.errors import AgileError, UnknownNameError

EXECUTORS = ("local", "process", "ray")
RAY_INSTALL_HINT = "pip install -e '.[ray]' (or: pip install 'ray[default]==2.61.0')"
CONNECT_TIMEOUT_S = 5.0  # a Ray address that does not answer within this is reported, not waited for
STOP_TIMEOUT_S = 3.0  # terminate -> kill grace period for pool workers
LOCAL_OBJECT_STORE_BYTES = 512 * 1024**2  # a local Ray's shared memory: items and results here are small
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class ExecutorError(AgileError):
    """The executor could not be started or reached (bad kind, missing Ray, unreachable address)."""


@dataclass
class Outcome:
    """What became of one item: its value, or why it failed."""

    index: int
    value: Any = None
    error: str | None = None  # one line; None = ok
    attempts: int = 1
    wall_s: float = 0.0  # time inside fn, on the worker
    worker: str = ""  # "pid 1234" or a Ray node id: for reports, never for answers

    @property
    def ok(self) -> bool:
        return self.error is None

    def unwrap(self):
        if self.error is not None:
            raise ExecutorError(f"item {self.index}: {self.error}")
        return self.value


def item_seed(seed: int, *key: object) -> int:
    """A 32-bit seed for the item named ``key`` under ``seed``: the same on every worker and every run."""
    digest = hashlib.sha256(repr((int(seed), *key)).encode()).digest()
    return int.from_bytes(digest[:4], "little")


def cpu_count() -> int:
    """Cores this process may use (the affinity mask, not the whole machine)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def atomic_write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _call(fn: Callable, item: Any) -> tuple[bool, Any, float]:
    """(ok, value or one-line error, seconds in fn)."""
    t0 = time.perf_counter()
    try:
        return True, fn(item), time.perf_counter() - t0
    except Exception as exc:  # noqa: BLE001 - the item's error travels back as text
        return False, error_line(exc), time.perf_counter() - t0


def error_line(exc: BaseException) -> str:
    """An AgileError's own message; any other exception prefixed with its type. One line."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return text if isinstance(exc, AgileError) and text else f"{type(exc).__name__}: {text}".rstrip(": ")


# --------------------------------------------------------------------------- local


class LocalExecutor:
    """Every item in this process, in order."""

    name = "local"
    workers = 1

    def map(self, fn: Callable, items: Sequence, *, retries: int = 1) -> list[Outcome]:
        out = []
        for i, item in enumerate(items):
            ok, value, wall = _call(fn, item)
            out.append(Outcome(i, value if ok else None, None if ok else value, 1, wall, f"pid {os.getpid()}"))
        return out

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --------------------------------------------------------------------------- process pool


def _die_with_parent() -> None:
    """Ask Linux to SIGKILL this worker when the driver dies, so no worker is ever orphaned."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:
        pass


def _worker_main(conn, parent_pid: int, warmup: Callable | None) -> None:
    """A pool worker: run (index, pickled (fn, item)) messages until None or the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group; the driver stops us
    _die_with_parent()
    if os.getppid() != parent_pid:  # the driver died before prctl took effect
        return
    if warmup is not None:
        _call(lambda _: warmup(), None)  # a failing warm-up shows again, as the items' error
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        index, payload = msg
        try:
            fn, item = pickle.loads(payload)
        except Exception as exc:  # noqa: BLE001 - e.g. the function's module is not importable here
            conn.send((index, False, f"cannot load the item in the worker: {error_line(exc)}", 0.0))
            continue
        ok, value, wall = _call(fn, item)
        try:
            conn.send((index, ok, value, wall))
        except Exception as exc:  # noqa: BLE001 - an unpicklable result is that item's error
            conn.send((index, False, f"result not picklable: {type(exc).__name__}: {exc}", wall))


@dataclass
class _Worker:
    proc: Any
    conn: Any


def _death_reason(proc) -> str:
    code = proc.exitcode
    if code is not None and code < 0:
        try:
            return f"worker process {proc.pid} was killed by {signal.Signals(-code).name}"
        except ValueError:
            pass
    return f"worker process {proc.pid} died (exit code {code})"


class ProcessExecutor:
    """A pool of ``workers`` processes (default: one per core) that live as long as the executor."""

    name = "process"

    def __init__(self, workers: int | None = None, *, warmup: Callable | None = None, start_method: str = "spawn"):
        if workers is not None and workers < 1:
            raise ExecutorError(f"--workers {workers}: must be >= 1")
        self.workers = workers or cpu_count()
        self._ctx: Any = mp.get_context(start_method)
        self._warmup = warmup
        self._pool: list[_Worker] = []
        self.on_dispatch: Callable[[int, int], None] | None = None  # (item index, worker pid): for tests
        for _ in range(self.workers):  # start now: the workers import while the driver prepares the items
            self._spawn()

    def _spawn(self) -> _Worker:
        parent, child = self._ctx.Pipe()
        env_before = {k: os.environ.get(k) for k in THREAD_VARS}
        os.environ.update({k: "1" for k in THREAD_VARS})  # one core per worker: no oversubscription
        try:
            proc = self._ctx.Process(target=_worker_main, args=(child, os.getpid(), self._warmup), daemon=True,
                                     name="agile-worker")
            proc.start()
        finally:
            for k, v in env_before.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        child.close()
        w = _Worker(proc, parent)
        self._pool.append(w)
        return w

    def _discard(self, w: _Worker) -> None:
        if w in self._pool:
            self._pool.remove(w)
        w.conn.close()
        if w.proc.is_alive():
            w.proc.kill()
        w.proc.join(STOP_TIMEOUT_S)

    def map(self, fn: Callable, items: Sequence, *, retries: int = 1) -> list[Outcome]:
        items = list(items)
        out: list[Outcome | None] = [None] * len(items)
        attempts = [0] * len(items)
        pending = deque(range(len(items)))
        idle = list(self._pool)
        busy: dict[int, tuple[_Worker, int]] = {}  # id(worker) -> (worker, item index)
        try:
            while pending or busy:
                while pending and (idle or len(self._pool) < self.workers):
                    w = idle.pop() if idle else self._spawn()
                    i = pending.popleft()
                    attempts[i] += 1
                    try:
                        w.conn.send((i, pickle.dumps((fn, items[i]))))
                    except (BrokenPipeError, OSError):  # died while idle: the item never started
                        attempts[i] -= 1
                        pending.appendleft(i)
                        self._discard(w)
                        continue
                    except Exception as exc:  # noqa: BLE001 - e.g. an item that does not pickle
                        out[i] = Outcome(i, error=f"cannot send the item to a worker: {type(exc).__name__}: {exc}",
                                         attempts=attempts[i])
                        idle.append(w)
                        continue
                    busy[id(w)] = (w, i)
                    if self.on_dispatch:
                        self.on_dispatch(i, w.proc.pid)
                if not busy:
                    continue
                handles = [w.conn for w, _ in busy.values()] + [w.proc.sentinel for w, _ in busy.values()]
                ready = set(wait_ready(handles))
                for key, (w, i) in list(busy.items()):
                    if w.conn not in ready and w.proc.sentinel not in ready:
                        continue
                    msg = None
                    try:
                        if w.conn.poll():
                            msg = w.conn.recv()
                    except (EOFError, OSError):
                        msg = None
                    if msg is not None:
                        _, ok, value, wall = msg
                        out[i] = Outcome(i, value if ok else None, None if ok else value, attempts[i], wall,
                                         f"pid {w.proc.pid}")
                        del busy[key]
                        idle.append(w)
                        continue
                    # The worker is gone (or going): its item is retried or reported.
                    w.proc.join(STOP_TIMEOUT_S)
                    reason = _death_reason(w.proc)
                    del busy[key]
                    self._discard(w)
                    if attempts[i] <= retries:
                        pending.appendleft(i)
                    else:
                        out[i] = Outcome(i, error=f"{reason} (tried {attempts[i]} times)", attempts=attempts[i])
        except BaseException:  # Ctrl-C, or a bug here: no worker may outlive the driver's call
            self.close()
            raise
        return out  # type: ignore[return-value]

    def close(self) -> None:
        """Stop every worker: ask (None), then SIGTERM, then SIGKILL, and reap them."""
        pool, self._pool = self._pool, []
        for w in pool:
            try:
                w.conn.send(None)
            except Exception:  # noqa: BLE001 - a dead or busy worker is terminated below
                pass
        deadline = time.monotonic() + 0.5
        for w in pool:
            w.proc.join(max(0.0, deadline - time.monotonic()))
            if w.proc.is_alive():
                w.proc.terminate()
        for w in pool:
            w.proc.join(STOP_TIMEOUT_S)
            if w.proc.is_alive():
                w.proc.kill()
                w.proc.join()
            w.conn.close()

    def pids(self) -> list[int]:
        return [w.proc.pid for w in self._pool]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass


# --------------------------------------------------------------------------- ray


def import_ray():
    try:
        import ray
    except ImportError:
        raise ExecutorError(f"--executor ray: Ray is not installed; install it with {RAY_INSTALL_HINT}") from None
    return ray


def _host_port(address: str) -> tuple[str, int] | None:
    """(host, port) of a Ray address to probe, or None for 'auto'/'local' (Ray resolves those itself)."""
    if address in ("auto", "local"):
        return None
    bare = address.split("://", 1)[-1].rstrip("/")
    host, sep, port = bare.rpartition(":")
    if not sep or not port.isdigit():
        raise ExecutorError(f"--ray-address '{address}': expected HOST:PORT (e.g. 10.0.0.5:6379), "
                            "ray://HOST:PORT or auto")
    return host.strip("[]") or "127.0.0.1", int(port)


def check_reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Fail in ``timeout_s`` with one line when nothing listens at a Ray address."""
    hp = _host_port(address)
    if hp is None:
        return
    try:
        with socket.create_connection(hp, timeout=timeout_s):
            pass
    except OSError as exc:
        why = "timed out" if isinstance(exc, socket.timeout) else (exc.strerror or type(exc).__name__).lower()
        raise ExecutorError(
            f"--ray-address {address}: no Ray cluster answers ({why} after <= {timeout_s:g} s); "
            "start one with `ray start --head` and pass the address it prints, or drop --ray-address "
            "for a local Ray") from None


def _ray_call(fn: Callable, item: Any) -> tuple[bool, Any, float, str]:
    import ray

    ok, value, wall = _call(fn, item)
    return ok, value, wall, f"pid {os.getpid()} on node {ray.get_runtime_context().get_node_id()[:8]}"


class RayExecutor:
    """Ray tasks (1 CPU each) on a cluster, or on a local Ray sized to this machine."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None):
        self.ray = ray = import_ray()
        address = address or os.environ.get("RAY_ADDRESS") or None
        self.address = address
        self._owns = False
        if address:
            check_reachable(address)
        if not ray.is_initialized():
            kwargs: dict[str, Any] = dict(include_dashboard=False, logging_level="ERROR", log_to_driver=False,
                                          configure_logging=True)
            if address:
                kwargs["address"] = address
            else:
                kwargs.update(num_cpus=workers or cpu_count(), address="local",
                              object_store_memory=LOCAL_OBJECT_STORE_BYTES)
            os.environ.setdefault("RAY_gcs_rpc_server_connect_timeout_s", str(int(CONNECT_TIMEOUT_S)))
            try:
                ray.init(**kwargs)
            except (ConnectionError, TimeoutError, RuntimeError) as exc:
                raise ExecutorError(f"--executor ray: cannot start or reach Ray at {address or 'a local Ray'}: "
                                    f"{str(exc).splitlines()[0]}") from None
            self._owns = True
        self.workers = int(ray.cluster_resources().get("CPU", 1))

    def map(self, fn: Callable, items: Sequence, *, retries: int = 1) -> list[Outcome]:
        ray = self.ray
        remote = ray.remote(num_cpus=1, max_retries=retries, retry_exceptions=False)(_ray_call)
        fn_ref = ray.put(fn)
        refs = [remote.remote(fn_ref, item) for item in items]
        out = []
        try:
            for i, ref in enumerate(refs):
                try:
                    ok, value, wall, where = ray.get(ref)
                    out.append(Outcome(i, value if ok else None, None if ok else value, 1, wall, where))
                except ray.exceptions.RayError as exc:  # worker died more than `retries` times, node lost, ...
                    first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                    out.append(Outcome(i, error=f"{type(exc).__name__}: {first}", attempts=retries + 1))
        except BaseException:
            for ref in refs:
                try:
                    ray.cancel(ref, force=True)
                except Exception:  # noqa: BLE001 - already finished
                    pass
            self.close()
            raise
        return out

    def close(self) -> None:
        if self._owns and self.ray.is_initialized():
            self.ray.shutdown()
        self._owns = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --------------------------------------------------------------------------- factory


def make_executor(kind: str = "local", *, workers: int | None = None, ray_address: str | None = None,
                  warmup: Callable | None = None):
    """``local`` | ``process`` | ``ray``; ``ray_address`` only with ``ray``.

    ``warmup`` (a module-level function) runs once in each new pool worker, e.g. to import heavy
    modules while the driver is still preparing the items.
    """
    if kind not in EXECUTORS:
        raise UnknownNameError.of("executor", kind, EXECUTORS, hint="see docs/scaling.md")
    if ray_address and kind != "ray":
        raise ExecutorError(f"--ray-address {ray_address}: only with --executor ray, got --executor {kind}")
    if kind == "local":
        return LocalExecutor()
    if kind == "process":
        return ProcessExecutor(workers, warmup=warmup)
    return RayExecutor(ray_address, workers)
