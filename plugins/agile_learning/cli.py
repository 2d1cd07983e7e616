"""``agile learn TASK`` (PPO in the kinematic env) and ``agile check-policy TASK``, added through ``agile_register_commands``."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Optional

import typer

from agile_core.cli.common import ExecutorOpt, JsonOpt, RayAddressOpt, WorkersOpt, echo_json, print_table
from agile_core.errors import UsageError


def _task(name: str):
    from agile_core.registry import default_registry

    from agile_core.errors import AgileError
    from agile_core.interfaces import LearnableTask

    reg = default_registry()
    task = reg.task(name)
    # The protocol check reads every member, so a broken task.yaml is a one-line error here, before any work.
    if not isinstance(task, LearnableTask):
        raise AgileError(f"task '{name}' (plugin '{reg.task_plugin[name]}') is not learnable: it lacks the "
                         "LearnableTask members (goal_cloud_box_m, env, ppo, …; see docs/plugins.md)")
    return task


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
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        from agile_learning.ppo import NOMINAL, POLICY, first_reaching, train

        from agile_learning.scale import learn_many_command, task_names_of

        names = task_names_of(task_names, all_tasks, collector_workers)
        task = [_task(n) for n in names][0]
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
        if len(names) > 1 or all_tasks or executor != "local":
            return learn_many_command(names, overrides, seed=seed, out=out, resume=resume, install=install,
                                      eval_every=eval_every, stop_at=stop_at, executor=executor,
                                      ray_address=ray_address, workers=workers, json_out=json_out,
                                      all_tasks=all_tasks)
        cfg = task.ppo.model_validate({**task.ppo.model_dump(), **overrides})
        out_dir = out or Path("out") / "learn" / task.name
        if not resume and (out_dir / "checkpoint.pt").exists():
            raise UsageError(f"{out_dir / 'checkpoint.pt'} exists; pass --resume to continue it or choose another --out")
        if resume:
            from agile_core.errors import ConfigError
            from agile_learning.ppo import load_checkpoint

            if not (out_dir / "checkpoint.pt").is_file():
                raise ConfigError(f"{out_dir / 'checkpoint.pt'}: no checkpoint to resume from; run without --resume first")
            load_checkpoint(out_dir / "checkpoint.pt", task.name)  # a corrupt file fails here, before any output

        progress = Progress(
            TextColumn(f"[bold]{task.name}"),
            BarColumn(),
            TextColumn("{task.completed:,}/{task.total:,} frames"),
            TextColumn("reward {task.fields[reward]:7.2f}"),
            TextColumn("success {task.fields[success]:5.1%}"),
            TextColumn("eval {task.fields[eval]}"),
            TimeElapsedColumn(),
            disable=json_out,
            transient=False,
        )
        with progress:
            bar = progress.add_task("learn", total=cfg.frames, reward=0.0, success=0.0, eval="-")

            def on_batch(row: dict) -> None:
                ev = f"{row['eval_success']:.0%}/{row['eval_collision']:.0%}" if "eval_success" in row else None
                fields = dict(reward=row["reward"], success=row["success_rate"])
                if ev:
                    fields["eval"] = ev
                progress.update(bar, completed=row["frames"], **fields)

            result = train(task, cfg, out_dir, seed=seed, resume=resume, eval_every=eval_every, on_batch=on_batch,
                           stop_at=None if stop_at is None else (stop_at, 1.0 - stop_at),
                           collector_workers=collector_workers, ray_address=ray_address)
        reached = first_reaching(result.history)
        summary = {
            "task": task.name,
            "frames": result.frames,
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
        else:
            typer.echo(
                f"{task.name}: {result.frames:,} frames in {result.wall_s:.1f} s; policy {out_dir / POLICY}"
                + (f"; installed into {task.data_dir}" if install else "")
            )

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
