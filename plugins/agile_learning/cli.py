"""``agile learn TASK`` (PPO in the kinematic env) and ``agile check-policy TASK``, added through ``agile_register_commands``."""

from __future__ import annotations

import shutil
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer

from agile_core.cli.common import ExecutorOpt, JsonOpt, RayAddressOpt, WorkersOpt, echo_json, print_table
from agile_core.errors import UsageError


_ABSENT = object()


def _learnable_members() -> list[str]:
    """The members LearnableTask (and the Task it extends) declares."""
    from agile_core.interfaces import LearnableTask

    return sorted({m for c in LearnableTask.__mro__ if c.__module__ == LearnableTask.__module__
                   for m in [*vars(c), *vars(c).get("__annotations__", {})] if not m.startswith("_")})


def _task(name: str):
    import inspect

    from agile_core.boundary import _describe
    from agile_core.errors import AgileError, PluginError
    from agile_core.registry import default_registry

    reg = default_registry()
    task = reg.task(name)
    what = f"task '{name}' (plugin '{reg.task_plugin[name]}')"
    # Every member is read here, so a broken task.yaml is a one-line error before any work. Read one by one,
    # not through isinstance(task, LearnableTask): that turns an AttributeError raised *inside* a property
    # into "lacks the member", hiding the plugin's real error.
    missing = []
    for member in _learnable_members():
        try:
            getattr(task, member)
        except AgileError:
            raise
        except AttributeError as exc:
            if inspect.getattr_static(task, member, _ABSENT) is _ABSENT:
                missing.append(member)
                continue
            raise PluginError(f"{what}: reading '{member}' raised {_describe(exc)}") from None
        except Exception as exc:  # noqa: BLE001 - the plugin's fault, reported as such
            raise PluginError(f"{what}: reading '{member}' raised {_describe(exc)}") from None
    if missing:
        raise AgileError(f"{what} is not learnable: it lacks the LearnableTask members {', '.join(missing)} "
                         "(see docs/plugins.md)")
    return task


_BOUNDS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}


def _ppo_settings(task, overrides: dict):
    """The task's PPO settings with the command line's overrides; a bad override is a one-line UsageError."""
    from pydantic import ValidationError

    try:
        return task.ppo.model_validate({**task.ppo.model_dump(), **overrides})
    except ValidationError as exc:
        err = exc.errors()[0]
        field = str(err["loc"][0]) if err["loc"] else ""
        if field not in overrides:  # not the command line's value: the task's own settings
            raise UsageError(f"task '{task.name}' ppo.{field}: {err['msg']}") from None
        value = err.get("input")
        value = f"{value:g}" if isinstance(value, float) else str(value)
        # The field's bounds, also for nan/inf (pydantic then names only the finiteness).
        bounds = [f"{_BOUNDS[k]} {getattr(m, k):g}" for m in type(task.ppo).model_fields[field].metadata
                  for k in _BOUNDS if getattr(m, k, None) is not None]
        finite = "a finite number " if err["type"] == "finite_number" else ""
        rule = f"must be {finite}{' and '.join(bounds)}".strip() if bounds or finite else err["msg"]
        raise UsageError(f"--{field.replace('_', '-')} {value}: {rule}") from None


def _check_out(out: Optional[Path]) -> None:
    """--out must be (or become) a folder: a file there fails only after the training has started."""
    if out is None:
        return
    p = out
    while not p.exists() and p != p.parent:
        p = p.parent
    if p.exists() and not p.is_dir():
        where = "" if p == out else f" ({p} is a file)"
        raise UsageError(f"--out {out}: not a directory{where}; choose a folder (it is created if missing)")


def _parse_hidden(text: Optional[str]) -> Optional[list[int]]:
    if text is None:
        return None
    try:
        sizes = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--hidden '{text}': expected comma-separated layer sizes, e.g. 64,64") from None
    if not sizes or min(sizes) <= 0:
        raise UsageError(f"--hidden '{text}': expected positive layer sizes, e.g. 64,64")
    return sizes


@contextmanager
def _progress(name: str, start: int, total: int, enabled: bool):
    """Yield an ``on_batch(row)`` callback that shows training progress from ``start`` to ``total`` frames.

    A live rich bar on a terminal; otherwise (a pipe, a log file, CI) one
    plain line per evaluation and at the end, so nothing depends on cursor
    control. Both stop at ``total``: the bar never overshoots.
    """
    if not enabled:
        yield None
        return

    def fmt_eval(row: dict) -> str | None:
        return f"{row['eval_success']:.0%}/{row['eval_collision']:.0%}" if "eval_success" in row else None

    if not sys.stdout.isatty():
        def on_line(row: dict) -> None:
            ev = fmt_eval(row)
            if ev or row["frames"] >= total:
                typer.echo(f"{name}: {min(row['frames'], total):,}/{total:,} frames, reward {row['reward']:.2f}, "
                           f"success {row['success_rate']:.1%}, eval {ev or '-'}, {row['wall_s']:.1f} s")

        yield on_line
        return

    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    progress = Progress(
        TextColumn(f"[bold]{name}"),
        BarColumn(),
        TextColumn("{task.completed:,}/{task.total:,} frames"),
        TextColumn("reward {task.fields[reward]:7.2f}"),
        TextColumn("success {task.fields[success]:5.1%}"),
        TextColumn("eval {task.fields[eval]}"),
        TimeElapsedColumn(),
        transient=False,
    )
    with progress:
        bar = progress.add_task("learn", total=total, completed=start, reward=0.0, success=0.0, eval="-")

        def on_batch(row: dict) -> None:
            fields = dict(reward=row["reward"], success=row["success_rate"])
            ev = fmt_eval(row)
            if ev:
                fields["eval"] = ev
            progress.update(bar, completed=min(row["frames"], total), **fields)

        yield on_batch


def register(app: typer.Typer) -> None:
    @app.command("learn")
    def learn(
        task_names: Optional[list[str]] = typer.Argument(
            None, metavar="TASK...", help="task name(s) (see tasks/); several (or --all) train one policy each"),
        all_tasks: bool = typer.Option(False, "--all", help="every learnable task (with --out: OUT/TASK each)"),
        frames: Optional[int] = typer.Option(None, "--frames", help="total env steps (default: task.yaml ppo.frames)"),
        seed: int = typer.Option(0, "--seed"),
        out: Optional[Path] = typer.Option(None, "--out", help="output folder (default: out/learn/TASK)"),
        resume: bool = typer.Option(False, "--resume", help="continue from OUT/checkpoint.pt"),
        install: bool = typer.Option(
            False, "--install", help="copy policy.pt and nominal.npz into tasks/TASK/ (the shipped policy)"
        ),
        n_envs: Optional[int] = typer.Option(None, "--n-envs", help="parallel environments"),
        frames_per_batch: Optional[int] = typer.Option(None, "--frames-per-batch"),
        lr: Optional[float] = typer.Option(None, "--lr"),
        epochs: Optional[int] = typer.Option(None, "--epochs"),
        minibatch_size: Optional[int] = typer.Option(None, "--minibatch-size"),
        entropy_coeff: Optional[float] = typer.Option(None, "--entropy-coeff"),
        init_std: Optional[float] = typer.Option(None, "--init-std"),
        hidden: Optional[str] = typer.Option(None, "--hidden", help="layer sizes, e.g. 64,64"),
        eval_every: int = typer.Option(5, "--eval-every", help="deterministic evaluation every N batches (0: never)"),
        stop_at: Optional[float] = typer.Option(
            None, "--stop-at", help="stop at the first evaluation with success >= S and collision <= 1 - S", min=0, max=1
        ),
        executor: str = ExecutorOpt,
        ray_address: Optional[str] = RayAddressOpt,
        workers: Optional[int] = WorkersOpt,
        collector_workers: int = typer.Option(
            0, "--collector-workers", min=0, help="one task: step the envs on N TorchRL RayCollector workers"),
        json_out: bool = JsonOpt,
    ) -> None:
        """Train TASK's disassembly policy with PPO and write policy.pt, nominal.npz, checkpoint.pt, logs/."""
        from agile_learning.ppo import NOMINAL, POLICY, TrainingInterrupted, first_reaching, planned_frames, train

        from agile_learning.scale import learn_many_command, task_names_of

        names = task_names_of(task_names, all_tasks, collector_workers)
        tasks = [_task(n) for n in names]
        task = tasks[0]
        overrides = {
            k: v
            for k, v in dict(
                frames=frames, n_envs=n_envs, frames_per_batch=frames_per_batch, lr=lr, epochs=epochs,
                minibatch_size=minibatch_size, entropy_coeff=entropy_coeff, init_std=init_std,
                hidden=_parse_hidden(hidden),
            ).items()
            if v is not None
        }
        if frames is not None and frames < 0:
            raise UsageError(f"--frames {frames}: must be >= 0")
        if frames == 0 and not resume:
            raise UsageError("--frames 0 trains nothing; pass --resume to rewrite the nominal path of a checkpoint")
        cfg = [_ppo_settings(t, overrides) for t in tasks][0]  # every task's, before any is trained
        _check_out(out)
        if len(names) > 1 or all_tasks or executor != "local":
            return learn_many_command(names, overrides, seed=seed, out=out, resume=resume, install=install,
                                      eval_every=eval_every, stop_at=stop_at, executor=executor,
                                      ray_address=ray_address, workers=workers, json_out=json_out,
                                      all_tasks=all_tasks)
        out_dir = out or Path("out") / "learn" / task.name
        if not resume and (out_dir / "checkpoint.pt").exists():
            raise UsageError(f"{out_dir / 'checkpoint.pt'} exists; pass --resume to continue it or choose another --out")
        frames_before = 0
        if resume:
            from agile_core.errors import ConfigError
            from agile_learning.ppo import load_checkpoint

            if not (out_dir / "checkpoint.pt").is_file():
                raise ConfigError(f"{out_dir / 'checkpoint.pt'}: no checkpoint to resume from; run without --resume first")
            # A corrupt file fails here, before any output.
            frames_before = int(load_checkpoint(out_dir / "checkpoint.pt", task.name)["frames"])
        total = planned_frames(cfg, frames_before)
        nothing_to_do = total <= frames_before
        if nothing_to_do and not json_out:
            typer.echo(f"{task.name}: the checkpoint already has {frames_before:,} frames (>= --frames {cfg.frames:,}); "
                       "nothing to train, policy and nominal path rewritten from it")

        with _progress(task.name, frames_before, total, enabled=not json_out and not nothing_to_do) as on_batch:
            try:
                result = train(task, cfg, out_dir, seed=seed, resume=resume, eval_every=eval_every, on_batch=on_batch,
                               stop_at=None if stop_at is None else (stop_at, 1.0 - stop_at),
                               collector_workers=collector_workers, ray_address=ray_address)
            except TrainingInterrupted as exc:
                typer.echo(f"{task.name}: {exc}", err=True)
                raise typer.Exit(130) from None
        reached = first_reaching(result.history)
        trained = result.frames - frames_before
        summary = {
            "task": task.name,
            "frames": result.frames,
            "frames_trained": trained,
            "seed": seed,
            "wall_s": round(result.wall_s, 1),
            "out": str(out_dir),
            "policy": str(out_dir / POLICY),
            "nominal": str(out_dir / NOMINAL),
            "wall_s_to_95": None if reached is None else round(reached["wall_s"], 1),
            "frames_to_95": None if reached is None else reached["frames"],
            "final": result.history[-1] if result.history else None,
        }
        if result.nominal_error:
            typer.echo(f"warning: no nominal path written: {result.nominal_error}", err=True)
            summary["nominal"] = None
        if install:
            if result.nominal_error:
                raise UsageError(f"--install: {task.name} has no nominal path yet; nothing installed")
            for f in (POLICY, NOMINAL):
                tmp = task.data_dir / f".{f}.tmp"
                shutil.copyfile(out_dir / f, tmp)
                tmp.replace(task.data_dir / f)
            summary["installed"] = str(task.data_dir)
        if json_out:
            echo_json(summary)
        elif trained > 0:
            typer.echo(
                f"{task.name}: trained {trained:,} frames in {result.run_wall_s:.1f} s"
                + (f" ({result.frames:,} frames, {result.wall_s:.1f} s in total)" if frames_before else "")
                + f"; policy {out_dir / POLICY}"
                + (f"; installed into {task.data_dir}" if install else "")
            )
        elif install:
            typer.echo(f"{task.name}: installed {out_dir / POLICY} into {task.data_dir}")

    @app.command("check-policy")
    def check_policy(
        task_name: str = typer.Argument(..., metavar="TASK"),
        policy: Optional[Path] = typer.Option(None, "--policy", help="policy file (default: tasks/TASK/policy.pt)"),
        episodes: int = typer.Option(200, "--episodes", min=1),
        seed: int = typer.Option(0, "--seed"),
        json_out: bool = JsonOpt,
    ) -> None:
        """Evaluate a policy deterministically on N fresh goals from the goal cloud."""
        from agile_learning.policy import load_policy
        from agile_learning.rollout import policy_stats

        task = _task(task_name)
        path = policy or task.policy_path
        net = load_policy(path, task.name)
        stats = {**policy_stats(task, net, episodes, seed), "policy": str(path)}
        if json_out:
            echo_json(stats)
            return
        print_table(
            f"policy check: {task.name}",
            ["episodes", "success rate", "collision rate", "mean steps", "mean return", "policy"],
            [[stats["episodes"], f"{stats['success_rate']:.3f}", f"{stats['collision_rate']:.3f}",
              f"{stats['mean_steps']:.1f}", f"{stats['mean_return']:.1f}", stats["policy"]]],
        )
