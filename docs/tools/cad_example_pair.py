"""Write the example CAD pair of docs/cad.md: a block with a chamfered blind hole and a chamfered pin (STL, mm).

A 40 × 40 × 25 mm block with a Ø10.2 mm hole 20 mm deep and a Ø10 mm pin 40 mm long standing in it, as a CAD
system exports an assembly (both in their assembled placement). Both round surfaces have 720 facets; the hole's
mouth and the pin's tip carry a 0.5 mm × 45° chamfer, as machined parts do (a sharp pin on a sharp hole is held
at the mouth by any arm whose lag exceeds the 0.1 mm gap). Flat faces are subdivided until each mesh has about
10,000 triangles, like a mesh library's export.

    .venv/bin/python docs/tools/cad_example_pair.py /tmp/cad     # writes /tmp/cad/block.stl, /tmp/cad/pin.stl
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import trimesh

CHAMFER_MM = 0.5
SECTIONS = 720
TRIANGLES = 10_000


def _revolved(profile_r_z_mm) -> trimesh.Trimesh:
    return trimesh.creation.revolve(np.asarray(profile_r_z_mm, dtype=float), sections=SECTIONS)


def _fine(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    while len(mesh.faces) < TRIANGLES:
        mesh = mesh.subdivide()
    return mesh


def write_pair(folder: Path) -> tuple[Path, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    c = CHAMFER_MM
    pin = _revolved([[0, -20], [5 - c, -20], [5, -20 + c], [5, 20], [0, 20]])  # (r, z): tip at z = -20 mm
    block = trimesh.creation.box([40.0, 40.0, 25.0])
    block.apply_translation([0.0, 0.0, -12.5])  # top face at z = 0
    hole = _revolved([[0, -20], [5.1, -20], [5.1, -c], [5.1 + c, 0.0], [5.1 + c, 1.0], [0, 1.0]])
    part = block.difference(hole, engine="manifold")
    paths = folder / "block.stl", folder / "pin.stl"
    _fine(part).export(paths[0])
    _fine(pin).export(paths[1])
    return paths


if __name__ == "__main__":
    for p in write_pair(Path(sys.argv[1] if len(sys.argv) > 1 else ".")):
        print(p)
