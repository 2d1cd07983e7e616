"""Print the deviation model's predictions for some robots, to commit before the physics runs them.

For every shipped task, all robots of ``robots/`` plus ``--robots-dir`` are allocated; for the robots named
in ``--robots`` the script prints the rank of their G, G, the probability, and from the physical model's
sources the predicted success (the share of parts it assembles), the share that catches on a ledge on its way
in, the stall's shortfall and the hold force
at the assembled pose (a markdown table, as in docs/physics_prereg/). Then run
``benchmarks/physics_validation.py`` and compare.

    .venv/bin/python benchmarks/physics_predictions.py --robots panda_1250,iiwa_1200
"""

from __future__ import annotations

import argparse
from pathlib import Path

from agile_core.cell import Cell, task_fit
from agile_core.deviation import realize_details

ROOT = Path(__file__).resolve().parents[1]
TASKS = ["peg_in_hole", "screwing", "connector_insertion"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", required=True, help="comma-separated names to predict")
    ap.add_argument("--robots-dir", type=Path, default=ROOT / "docs" / "physics_variants")
    a = ap.parse_args()
    new = set(a.robots.split(","))
    cell = Cell(robots_dir=[a.robots_dir])
    print(f"| task | robot | G rank of {len(cell.robots)} | G | probability | predicted success "
          f"| caught on a ledge | predicted stall short mm | predicted hold N |")
    print("|---|---|---|---|---|---|---|---|---|")
    for task in TASKS:
        run = cell.run(task)
        real = realize_details([r.spec for r in run.robots], run.paths, run.models, "physical",
                               localization_m=cell.localization_mm * 1e-3, clearance_m=run.task.clearance_m,
                               fit=task_fit(run.task, run.task.nominal_path(), run.task.clearance_m, run.T_world_part))
        order = sorted((r for r in run.report.robots if r.score is not None), key=lambda r: r.score)
        rank = {r.name: i + 1 for i, r in enumerate(order)}
        for rep, x in zip(run.report.robots, real):
            if rep.name in new and rep.score is not None:
                s = x.sources
                print(f"| {task} | {rep.name} | {rank[rep.name]} | {rep.score:.1f} | {rep.probability:.3f} "
                      f"| {s.get('predicted_success', 1.0):.2f} | {s.get('caught_share', [0.0])[-1]:.2f} "
                      f"| {s.get('stall_short_mm', 0.0):.2f} "
                      f"| {s['hold_force_n'][-1]:.3f} |")
        print(f"| {task} | (chosen) | {order[0].name if order else '-'} | | | | | | |")


if __name__ == "__main__":
    main()
