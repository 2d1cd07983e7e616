"""agile_core.executor: same answers under local / process / ray, faults, Ctrl-C, and the CLI wiring."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from agile_core.executor import (
    ExecutorError,
    LocalExecutor,
    ProcessExecutor,
    atomic_write_bytes,
    item_seed,
    make_executor,
)

PROJECT = Path(__file__).resolve().parents[1]


def draw(item: tuple[int, str]) -> list[float]:
    """A seeded computation: the answer depends on the item's own seed only."""
    seed, name = item
    return np.random.default_rng(item_seed(seed, name)).normal(size=3).tolist()


def fail_on_odd(x: int) -> int:
    if x % 2:
        raise ValueError(f"odd item {x}")
    return x


def pid_then_sleep(item: tuple[str, float]) -> int:
    """Write this worker's pid to ``item[0]`` (for the test to kill it), then work for ``item[1]`` s."""
    path, seconds = item
    Path(path).write_text(str(os.getpid()))
    time.sleep(seconds)
    return os.getpid()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    state = Path(f"/proc/{pid}/stat").read_text().split()[2] if Path(f"/proc/{pid}/stat").exists() else "X"
    return state not in ("Z", "X")


def _kill_when_written(path: Path, timeout_s: float = 60.0) -> threading.Thread:
    def run():
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            if path.exists() and path.read_text():
                os.kill(int(path.read_text()), signal.SIGKILL)
                return
            time.sleep(0.05)

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


ITEMS = [(7, name) for name in ("panda", "ur5e", "iiwa", "panda_soft", "ur5e_sloppy")]


def test_item_seed_is_a_function_of_the_item_only():
    assert item_seed(0, "panda", 3) == item_seed(0, "panda", 3)
    seeds = {item_seed(s, n, r) for s in (0, 1) for n in ("panda", "ur5e") for r in range(4)}
    assert len(seeds) == 16
    assert all(0 <= s < 2**32 for s in seeds)


def test_local_and_process_give_identical_results_in_item_order():
    ref = [o.unwrap() for o in LocalExecutor().map(draw, ITEMS)]
    with ProcessExecutor(2) as ex:
        out = ex.map(draw, ITEMS)
        assert [o.unwrap() for o in out] == ref
        assert len({o.worker for o in out}) >= 1 and all(o.worker.startswith("pid ") for o in out)
        assert [o.index for o in out] == list(range(len(ITEMS)))


def test_an_exception_is_that_items_error_and_is_not_retried():
    for ex in (LocalExecutor(), ProcessExecutor(2)):
        with ex:
            out = ex.map(fail_on_odd, range(5), retries=2)
        assert [o.ok for o in out] == [True, False, True, False, True]
        assert out[1].error == "ValueError: odd item 1" and out[1].attempts == 1
        with pytest.raises(ExecutorError, match="item 3: ValueError: odd item 3"):
            out[3].unwrap()


def test_a_worker_killed_mid_task_is_retried_and_the_others_complete(tmp_path):
    marker = tmp_path / "pid"
    with ProcessExecutor(2) as ex:
        killed = set()

        def on_dispatch(i, pid):
            if i == 0 and not killed:  # kill the first attempt of item 0 while it works
                killed.add(pid)
                threading.Timer(0.5, os.kill, (pid, signal.SIGKILL)).start()

        ex.on_dispatch = on_dispatch
        items = [(str(marker), 2.0)] + [(str(tmp_path / f"p{i}"), 0.1) for i in range(4)]
        out = ex.map(pid_then_sleep, items, retries=1)
    assert all(o.ok for o in out), [o.error for o in out]
    assert out[0].attempts == 2 and int(out[0].worker.split()[1]) not in killed
    assert all(o.attempts == 1 for o in out[1:])


def test_a_worker_killed_with_no_retries_left_is_reported_with_the_reason(tmp_path):
    marker = tmp_path / "pid"
    killer = _kill_when_written(marker)
    items = [(str(marker), 30.0)] + [(str(tmp_path / f"p{i}"), 0.1) for i in range(3)]
    t0 = time.monotonic()
    with ProcessExecutor(2) as ex:
        out = ex.map(pid_then_sleep, items, retries=0)
    killer.join()
    assert time.monotonic() - t0 < 20
    assert not out[0].ok
    assert "killed by SIGKILL" in out[0].error and "tried 1 times" in out[0].error
    assert all(o.ok for o in out[1:])


DRIVER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    sys.path.insert(0, {tests!r})
    from agile_core.executor import make_executor
    from test_executor import pid_then_sleep

    if __name__ == "__main__":
        ex = make_executor({kind!r}, workers=2)
        if {kind!r} == "ray":
            import ray
            import test_executor
            ray.cloudpickle.register_pickle_by_value(test_executor)
            print("SESSION", ray._private.worker._global_node.get_session_dir_path(), flush=True)
        out = Path({out!r})
        ex.map(pid_then_sleep, [(str(out / f"w{{i}}"), 60.0) for i in range(2)])
""")


def _ctrl_c(kind: str, tmp_path: Path) -> tuple[subprocess.CompletedProcess, list[int], str]:
    script = tmp_path / "driver.py"
    script.write_text(DRIVER.format(tests=str(PROJECT / "tests"), kind=kind, out=str(tmp_path)))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    pid_files = [tmp_path / "w0", tmp_path / "w1"]
    t_end = time.monotonic() + 90
    while time.monotonic() < t_end and not all(f.exists() and f.read_text() for f in pid_files):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    pids = [int(f.read_text()) for f in pid_files]
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: SIGINT to the whole group
    out, err = proc.communicate(timeout=60)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err), pids, out


def test_ctrl_c_stops_the_pool_and_leaves_no_worker(tmp_path):
    done, pids, _ = _ctrl_c("process", tmp_path)
    assert done.returncode != 0 and "KeyboardInterrupt" in done.stderr
    time.sleep(0.5)
    assert not [p for p in pids if _alive(p)]


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "sub" / "policy.pt"
    atomic_write_bytes(target, b"abc")
    assert target.read_bytes() == b"abc"
    atomic_write_bytes(target, b"xyz")
    assert target.read_bytes() == b"xyz" and sorted(p.name for p in target.parent.iterdir()) == ["policy.pt"]


def test_bad_executor_names_and_options_are_one_line_errors():
    with pytest.raises(Exception, match="unknown executor 'threads'; available: local, process, ray"):
        make_executor("threads")
    with pytest.raises(ExecutorError, match="only with --executor ray"):
        make_executor("process", ray_address="127.0.0.1:6379")
    with pytest.raises(ExecutorError, match="expected HOST:PORT"):
        make_executor("ray", ray_address="nowhere")


def test_without_ray_installed_executor_ray_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ExecutorError, match=r"Ray is not installed; install it with pip install -e '\.\[ray\]'"):
        make_executor("ray")


def test_an_unreachable_ray_address_fails_within_10_s():
    pytest.importorskip("ray")
    t0 = time.monotonic()
    with pytest.raises(ExecutorError, match="--ray-address 127.0.0.1:1: no Ray cluster answers"):
        make_executor("ray", ray_address="127.0.0.1:1")
    assert time.monotonic() - t0 < 10


# ---------------------------------------------------------------- Ray (a local Ray on 2 CPUs)


@pytest.fixture(scope="module")
def ray_ex():
    pytest.importorskip("ray")
    ex = make_executor("ray", workers=2)
    import ray

    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # Ray workers need not import this file
    yield ex
    ex.close()


@pytest.mark.slow
def test_ray_gives_the_same_results_as_local(ray_ex):
    ref = [o.unwrap() for o in LocalExecutor().map(draw, ITEMS)]
    out = ray_ex.map(draw, ITEMS)
    assert [o.unwrap() for o in out] == ref
    errs = ray_ex.map(fail_on_odd, range(3))
    assert [o.ok for o in errs] == [True, False, True] and errs[1].error == "ValueError: odd item 1"


@pytest.mark.slow
def test_ray_retries_a_killed_worker_and_reports_one_killed_too_often(ray_ex, tmp_path):
    marker = tmp_path / "pid"
    killer = _kill_when_written(marker)
    out = ray_ex.map(pid_then_sleep, [(str(marker), 3.0), (str(tmp_path / "b"), 0.1)], retries=1)
    killer.join()
    assert all(o.ok for o in out), [o.error for o in out]  # the retry wrote the marker again, and lived
    marker2 = tmp_path / "pid2"
    killer = _kill_when_written(marker2)
    out = ray_ex.map(pid_then_sleep, [(str(marker2), 30.0), (str(tmp_path / "c"), 0.1)], retries=0)
    killer.join()
    assert not out[0].ok and "Worker" in out[0].error, out[0].error
    assert out[1].ok


@pytest.mark.slow
def test_ctrl_c_stops_a_local_ray_and_leaves_no_process(tmp_path):
    pytest.importorskip("ray")
    done, pids, stdout = _ctrl_c("ray", tmp_path)
    assert done.returncode != 0
    session = next(line.split()[1] for line in stdout.splitlines() if line.startswith("SESSION"))
    time.sleep(1.0)
    left = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                if session.encode() in (proc / "cmdline").read_bytes() and _alive(int(proc.name)):
                    left.append(int(proc.name))
            except OSError:
                pass
    assert not left and not [p for p in pids if _alive(p)]


# ---------------------------------------------------------------- the commands


@pytest.mark.slow
def test_validate_figures_are_identical_under_local_process_and_ray(cli):
    pytest.importorskip("ray")
    args = ["validate", "peg_in_hole", "--robots", "ur5e_sloppy", "--robots-dir",
            str(PROJECT / "docs" / "physics_variants"), "--runs", "2", "--json"]  # 2 runs: 2 items
    outs = {}
    for kind in ("local", "process", "ray"):
        res = cli(*args, "--executor", kind, "--workers", "2")
        assert res.exit_code == 0, res.output
        outs[kind] = json.loads(res.stdout)
    assert outs["local"]["robots"][0]["runs"] == 2 and outs["local"]["robots"][0]["feasible"]
    assert outs["local"] == outs["process"] == outs["ray"]


def test_validate_with_an_unreachable_ray_address_is_one_line(cli):
    pytest.importorskip("ray")
    t0 = time.monotonic()
    res = cli("validate", "peg_in_hole", "--robots", "panda", "--runs", "1", "--executor", "ray",
              "--ray-address", "127.0.0.1:1")
    assert res.exit_code == 1
    assert res.output.startswith("error: --ray-address 127.0.0.1:1: no Ray cluster answers")
    assert len(res.output.strip().splitlines()) == 1 and "Traceback" not in res.output
    assert time.monotonic() - t0 < 30  # start-up included, on a loaded machine; the probe itself is <= 5 s (above)


def _without_timings(obj):
    if isinstance(obj, dict):
        return {k: _without_timings(v) for k, v in obj.items() if k != "elapsed_ms"}
    if isinstance(obj, list):
        return [_without_timings(v) for v in obj]
    return obj


@pytest.mark.slow
def test_allocate_many_tasks_gives_the_same_json_under_the_process_pool(cli, tmp_path):
    args = ["allocate", "peg_in_hole", "screwing", "connector_insertion", "--json"]
    local = cli(*args)
    pooled = cli(*args, "--executor", "process", "--workers", "2", "--plot", str(tmp_path / "g.png"))
    assert local.exit_code == 0 and pooled.exit_code == 0, pooled.output
    a, b = json.loads(local.stdout), json.loads(pooled.stdout)
    assert [r["task"] for r in b] == ["peg_in_hole", "screwing", "connector_insertion"]
    assert _without_timings(a) == _without_timings(b)
    assert (tmp_path / "g.png").stat().st_size > 0  # the driver put the TaskRuns back together for the plot


LEARN = ["--frames", "1024", "--n-envs", "32", "--frames-per-batch", "512", "--eval-every", "0", "--json"]


@pytest.mark.slow
def test_learn_several_tasks_in_workers_matches_in_process_training(cli, tmp_path):
    import torch

    local = cli("learn", "peg_in_hole", "screwing", *LEARN, "--out", str(tmp_path / "local"))
    pooled = cli("learn", "peg_in_hole", "screwing", *LEARN, "--out", str(tmp_path / "pool"), "--executor", "process",
                 "--workers", "2")
    assert local.exit_code == 0 and pooled.exit_code == 0, pooled.output
    summaries = json.loads(pooled.stdout)
    assert [s["task"] for s in summaries] == ["peg_in_hole", "screwing"] and all(s["frames"] == 1024 for s in summaries)
    for task in ("peg_in_hole", "screwing"):
        a = torch.load(tmp_path / "local" / task / "policy.pt", weights_only=True)["state_dict"]
        b = torch.load(tmp_path / "pool" / task / "policy.pt", weights_only=True)["state_dict"]
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
        files = sorted(p.name for p in (tmp_path / "pool" / task).iterdir())
        assert files == ["checkpoint.pt", "logs", "policy.pt"]  # written by the driver, no temporary left
        assert "<out>" not in (s := summaries[0])["nominal_error"] and str(tmp_path / "pool") in s["nominal_error"]


def test_learn_usage_errors_name_the_fix(cli):
    r = cli("learn", "peg_in_hole", "--all")
    assert r.exit_code == 2 and "drop the task names" in r.output
    r = cli("learn", "peg_in_hole", "screwing", "--resume")
    assert r.exit_code == 2 and "--resume continues one task" in r.output
    r = cli("learn", "peg_in_hole", "screwing", "--collector-workers", "2")
    assert r.exit_code == 2 and "spreads one task's collection" in r.output
    r = cli("learn")
    assert r.exit_code == 2 and "or pass --all" in r.output


@pytest.mark.slow
def test_learn_with_torchrl_ray_collector_workers(cli, tmp_path):
    pytest.importorskip("ray")
    r = cli("learn", "peg_in_hole", *LEARN, "--collector-workers", "2", "--out", str(tmp_path))
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    assert summary["frames"] == 1024 and (tmp_path / "policy.pt").is_file()


@pytest.mark.slow
def test_ray_collector_workers_collect_with_the_drivers_latest_weights():
    """The learner changes its weights on the driver; the next batch from every remote collector uses them."""
    pytest.importorskip("ray")
    import torch
    from torchrl.envs.utils import ExplorationType

    from agile_core.registry import default_registry
    from agile_learning.env import AssemblyEnv
    from agile_learning.ppo import build_modules
    from agile_learning.scale import ray_collector

    task = default_registry().task("peg_in_hole")
    cfg = task.ppo.model_validate({**task.ppo.model_dump(), "n_envs": 8})
    env = AssemblyEnv(task, 8, 0)
    net, actor, _ = build_modules(env.core.obs_dim, env.core.action_dim, cfg)
    collector = ray_collector(task, cfg, actor, seed=0, frames_per_batch=32, total_frames=96, workers=2,
                              exploration_type=ExplorationType.RANDOM)
    try:
        batches = iter(collector)
        first = next(batches)
        assert first.numel() == 32 and not torch.allclose(first.get("loc"), torch.full_like(first.get("loc"), 0.7))
        with torch.no_grad():  # what an optimisation step does, made recognisable: loc = 0.7 everywhere
            net.body[-1].weight.zero_()
            net.body[-1].bias[: env.core.action_dim] = 0.7
        collector.update_policy_weights_()
        second = next(batches)
        assert torch.allclose(second.get("loc"), torch.full_like(second.get("loc"), 0.7))
    finally:
        collector.shutdown()


def test_an_item_a_worker_cannot_load_is_that_items_error(tmp_path):
    import types

    mod = types.ModuleType("agile_gone_module")  # importable here, not in a spawned worker
    exec("def f(x):\n    return x\n", mod.__dict__)
    sys.modules["agile_gone_module"] = mod
    try:
        with ProcessExecutor(1) as ex:
            out = ex.map(mod.f, [1, 2], retries=1)
            again = ex.map(draw, ITEMS[:1])  # the worker lives on
    finally:
        del sys.modules["agile_gone_module"]
    assert [o.ok for o in out] == [False, False] and all(o.attempts == 1 for o in out)
    assert out[0].error.startswith("cannot load the item in the worker: ModuleNotFoundError")
    assert again[0].ok
