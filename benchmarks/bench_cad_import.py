"""`agile task new` on a 20k-triangle pair: first run (decomposition) vs the cached re-run, and the learning scene.

The pair is made in code: a 40 × 40 × 25 mm block with a Ø10.2 mm blind hole
and a Ø10 mm pin, their round surfaces in fine facets and the flat faces
subdivided until the two meshes hold about 20,000 triangles together (what a
mesh library exports for such parts). Prints the times, the ratio first /
cached, and what the imported task costs the learner: the batched collision
check of its hulls against the shipped peg-in-hole's primitives (same fit).

    .venv/bin/python benchmarks/bench_cad_import.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_time  # noqa: E402

from agile_cad.kind import Kind  # noqa: E402
from agile_cad.new import new_task  # noqa: E402
from agile_core.collision import BatchCollider  # noqa: E402
from agile_tasks.task import AssemblyTask  # noqa: E402

TARGET_TRIANGLES = 20_000


def _fine(mesh, target: int):
    while len(mesh.faces) < target:
        mesh = mesh.subdivide()
    return mesh


def make_pair(folder: Path) -> tuple[Path, Path, int]:
    block = trimesh.creation.box([40.0, 40.0, 25.0])
    block.apply_translation([0.0, 0.0, -12.5])
    hole = trimesh.creation.cylinder(radius=5.1, height=21.0, sections=720)
    hole.apply_translation([0.0, 0.0, -20.0 + 10.5])
    part = _fine(block.difference(hole, engine="manifold"), TARGET_TRIANGLES // 2)
    pin = _fine(trimesh.creation.cylinder(radius=5.0, height=40.0, sections=720), TARGET_TRIANGLES // 2)
    pin.apply_translation([0.0, 0.0, 0.0])  # tip at -20: assembled placement
    part.export(folder / "block.stl")
    pin.export(folder / "pin.stl")
    return folder / "block.stl", folder / "pin.stl", len(part.faces) + len(pin.faces)


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        part, pin, n_tri = make_pair(d)
        t = time.perf_counter()
        folder = new_task("bench", part, pin, tasks_dir=d / "tasks", say=lambda s: print("  " + s))
        first_s = time.perf_counter() - t
        t = time.perf_counter()
        new_task("bench", part, pin, tasks_dir=d / "tasks", force=True, say=lambda s: None)
        cached_s = time.perf_counter() - t
        print(f"agile task new, {n_tri} triangles: first {first_s:.1f} s (target <= 60 s), "
              f"cached re-run {cached_s:.2f} s (target <= 2 s), ratio {first_s / cached_s:.0f}x")

        task = AssemblyTask(folder, {"mesh": Kind()})
        from agile_core.registry import default_registry

        peg = default_registry().task("peg_in_hole")
        rng = np.random.default_rng(0)
        pos = np.tile(task.assembled_pos_m, (256, 1)) + np.c_[rng.normal(0, 1e-4, (256, 2)), rng.uniform(0, 0.03, 256)]
        quat = np.tile([1.0, 0.0, 0.0, 0.0], (256, 1))
        out = {}
        for name, t_ in (("peg_in_hole (primitives)", peg), ("imported (hulls)", task)):
            t = time.perf_counter()
            c = BatchCollider(t_.geoms(), 256, t_.name + "-bench")
            compile_s = time.perf_counter() - t
            out[name] = median_time(lambda c=c: c.min_distance_m(pos, quat), repeats=5, number=5)
            print(f"{name}: {len(t_.geoms())} geoms, compile 256 copies {compile_s:.1f} s, "
                  f"256 collision checks {out[name] * 1e3:.1f} ms")
        a, b = out.values()
        print(f"collision check imported / primitives: {b / a:.2f}x")


if __name__ == "__main__":
    main()
