"""``agile learn`` at scale: many tasks through an executor, and one task's collection on Ray.

* :func:`learn_many` trains one policy per task through ``agile_core.executor`` (in-process,
  a process pool or Ray). A worker trains into a scratch folder of its own and returns the
  files' bytes; the driver alone writes them (atomically) into ``OUT/TASK/``, so a worker on
  another node needs no shared file system and a killed worker leaves no half-written policy.
  Each task uses the seed it would get from ``agile learn TASK --seed S``: the answers do
  not depend on which worker ran them.
* :func:`ray_collector` is TorchRL's own ``RayCollector``: ``N`` remote collectors step
  their environments (seeds ``seed + 1000·i``) while the learner stays on the driver.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agile_core.errors import AgileError, UsageError
from agile_core.executor import atomic_write_bytes

OUT_MARK = "<out>"  # stands for the task's output folder in a worker's messages
COLLECTOR_SEED_STRIDE = 1000  # remote collector i steps envs seeded seed + 1000 * i


@dataclass(frozen=True)
class LearnItem:
    """One task to train (picklable: the worker looks the task up in its default registry)."""

    task: str
    overrides: dict = field(default_factory=dict)  # PPOSettings fields given on the command line
    seed: int = 0
    eval_every: int = 5
    stop_at: tuple[float, float] | None = None


def learn_item(item: LearnItem) -> dict:
    """Train ``item.task`` in a scratch folder; return the summary and every file written, as bytes."""
    from agile_core.registry import default_registry
    from agile_learning.ppo import train

    task = default_registry().task(item.task)
    cfg = task.ppo.model_validate({**task.ppo.model_dump(), **item.overrides})
    with tempfile.TemporaryDirectory(prefix=f"agile-learn-{item.task}-") as scratch:
        result = train(task, cfg, Path(scratch), seed=item.seed, eval_every=item.eval_every, stop_at=item.stop_at)
        files = {str(p.relative_to(scratch)): p.read_bytes() for p in sorted(Path(scratch).rglob("*")) if p.is_file()}
    error = None if result.nominal_error is None else result.nominal_error.replace(scratch, OUT_MARK)
    return {"frames": result.frames, "wall_s": result.wall_s, "history": result.history,
            "nominal_error": error, "files": files}


def learnable_task_names(registry) -> list[str]:
    from agile_core.interfaces import LearnableTask

    return sorted(n for n, t in registry.tasks.items() if isinstance(t, LearnableTask))


def learn_many(items: list[LearnItem], out_dirs: list[Path], executor) -> list[dict]:
    """Train every item through ``executor``; write item i's files into ``out_dirs[i]``; one summary per task.

    A task whose training failed (or whose worker died) has ``"error"`` and no files; the others complete.
    """
    for out_dir in out_dirs:
        if (out_dir / "checkpoint.pt").exists():
            raise UsageError(f"{out_dir / 'checkpoint.pt'} exists; choose another --out "
                             "(--resume continues one task: agile learn TASK --resume)")
    summaries = []
    for item, out_dir, outcome in zip(items, out_dirs, executor.map(learn_item, items)):
        summary: dict[str, Any] = {"task": item.task, "seed": item.seed, "out": str(out_dir), "worker": outcome.worker}
        if not outcome.ok:
            summaries.append({**summary, "error": outcome.error})
            continue
        res = outcome.value
        for rel, data in res["files"].items():
            atomic_write_bytes(out_dir / rel, data)
        summaries.append({**summary, "frames": res["frames"], "wall_s": round(res["wall_s"], 1),
                          "policy": str(out_dir / "policy.pt"),
                          "nominal": None if res["nominal_error"] else str(out_dir / "nominal.npz"),
                          "nominal_error": res["nominal_error"] and res["nominal_error"].replace(OUT_MARK, str(out_dir)),
                          "final": res["history"][-1] if res["history"] else None})
    return summaries


def make_remote_env(task_name: str, n_envs: int, seed: int):
    """An AssemblyEnv built on a remote collector (module-level: Ray sends it by name)."""
    from agile_core.registry import default_registry
    from agile_learning.env import AssemblyEnv

    return AssemblyEnv(default_registry().task(task_name), n_envs, seed)


def ray_collector(task, cfg, actor, *, seed: int, frames_per_batch: int, total_frames: int, workers: int,
                  exploration_type, ray_address: str | None = None):
    """TorchRL's ``RayCollector`` with ``workers`` remote collectors of ``cfg.n_envs // workers`` envs each.

    Synchronous: every batch has ``frames_per_batch`` frames, a slice from each collector, all collected
    with the driver's current weights (``update_policy_weights_`` after each optimisation step).
    """
    from functools import partial

    from agile_core.executor import RayExecutor
    from torchrl.collectors import Collector
    from torchrl.collectors.distributed import RayCollector

    class AgileRayCollector(RayCollector):
        def shutdown(self, *args, **kwargs):  # then stop the Ray this command started (if it did)
            super().shutdown(*args, **kwargs)
            ray_ex.close()

    if workers < 1:
        raise UsageError(f"--collector-workers {workers}: must be >= 1")
    ray_ex = RayExecutor(ray_address)  # connects (or starts a local Ray) with the executor's checks and messages
    n_envs = max(1, cfg.n_envs // workers)
    step = n_envs * workers
    fpb = max(step, frames_per_batch - frames_per_batch % step)
    try:
        collector = AgileRayCollector(
            [partial(make_remote_env, task.name, n_envs, seed + COLLECTOR_SEED_STRIDE * i) for i in range(workers)],
            actor,
            collector_class=Collector,
            collector_kwargs={"auto_register_policy_transforms": False},
            frames_per_batch=fpb,
            total_frames=total_frames,
            exploration_type=exploration_type,
            remote_configs={"num_cpus": 1, "memory": 1024**3},
            sync=True,
            update_after_each_batch=False,
        )
        collector.update_policy_weights_()  # the remote collectors start from the driver's weights
        return collector
    except Exception as exc:  # noqa: BLE001 - Ray/TorchRL set-up errors are the user's to fix
        ray_ex.close()
        raise AgileError(f"--collector-workers {workers}: could not start TorchRL's RayCollector "
                         f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None


def task_names_of(names: list[str] | None, all_tasks: bool, collector_workers: int = 0) -> list[str]:
    """The tasks ``agile learn`` was given (``TASK...`` or ``--all``), checked for usage errors."""
    from agile_core.registry import default_registry

    if all_tasks and names:
        raise UsageError(f"--all trains every task; drop the task names ({', '.join(names)}) or --all")
    chosen = learnable_task_names(default_registry()) if all_tasks else list(names or [])
    if not chosen:
        raise UsageError("no task given: name one (see `agile tasks list`) or pass --all")
    if len(set(chosen)) != len(chosen):
        raise UsageError(f"task names repeat: {', '.join(chosen)}")
    if collector_workers and len(chosen) > 1:
        raise UsageError(f"--collector-workers {collector_workers} spreads one task's collection; "
                         f"got {len(chosen)} tasks (use --executor ray for several)")
    return chosen


def learn_many_command(names: list[str], overrides: dict, *, seed: int, out: Path | None, resume: bool,
                       install: bool, eval_every: int, stop_at: float | None, executor: str,
                       ray_address: str | None, workers: int | None, json_out: bool, all_tasks: bool = False) -> None:
    """``agile learn A B ...`` / ``--all`` / ``--executor``: one policy per task, a table (or JSON) at the end."""
    import typer

    from agile_core.cli.common import echo_json, print_table
    from agile_core.executor import make_executor
    from agile_core.registry import default_registry

    if resume:
        raise UsageError(f"--resume continues one task's checkpoint; got {', '.join(names)} "
                         "(run agile learn TASK --resume)")
    # One task: OUT is its folder, as with the in-process `agile learn TASK`; several: OUT/TASK each.
    out_dirs = ([out or Path("out") / "learn" / names[0]] if len(names) == 1 and not all_tasks
                else [(out or Path("out") / "learn") / n for n in names])
    items = [LearnItem(n, overrides, seed, eval_every, None if stop_at is None else (stop_at, 1.0 - stop_at))
             for n in names]
    with make_executor(executor, workers=workers, ray_address=ray_address, warmup=default_registry) as ex:
        if not json_out:
            typer.echo(f"learning {len(items)} task(s) on {ex.name} ({ex.workers} worker(s))", err=True)
        summaries = learn_many(items, out_dirs, ex)
    reg = default_registry()
    for s in summaries:
        if install and "error" not in s:
            if s["nominal"] is None:
                s["install_error"] = f"{s['task']} has no nominal path yet; nothing installed"
                continue
            data_dir = reg.task(s["task"]).data_dir
            for f in ("policy.pt", "nominal.npz"):
                atomic_write_bytes(data_dir / f, (Path(s["out"]) / f).read_bytes())
            s["installed"] = str(data_dir)
    failed = [s for s in summaries if "error" in s]
    if json_out:
        echo_json(summaries)
    else:
        print_table("learn", ["task", "frames", "wall s", "eval success", "out", "note"],
                    [[s["task"], s.get("frames", "-"), s.get("wall_s", "-"), _eval_success(s), s["out"],
                      s.get("error") or s.get("install_error") or s.get("nominal_error") or
                      (f"installed into {s['installed']}" if s.get("installed") else "")] for s in summaries])
    if failed:
        raise AgileError(f"{len(failed)} of {len(summaries)} task(s) failed: "
                         + "; ".join(f"{s['task']}: {s['error']}" for s in failed))


def _eval_success(summary: dict) -> str:
    v = (summary.get("final") or {}).get("eval_success")
    return "-" if v is None else f"{v:.0%}"
