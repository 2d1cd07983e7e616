"""Task kind ``mesh``: a part and an insert from the product's CAD files, as convex hull pieces.

``agile task new`` writes the folder; this kind only reads it. Every path in
the ``geometry:`` section is relative to the task folder and must stay inside
it (``../../etc/passwd`` is refused).
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from agile_core.interfaces import TaskGeometry
from agile_core.safe_paths import resolve_inside
from agile_cad.decompose import Decomposition

MESH_FILE_SUFFIXES = (".stl", ".obj")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


def _inside_path(value: str) -> str:
    p = PurePosixPath(value.replace("\\", "/"))
    if p.is_absolute() or ".." in p.parts or not p.parts:
        raise ValueError(f"'{value}' escapes the task folder; mesh paths must be relative paths inside it")
    if p.suffix.lower() not in MESH_FILE_SUFFIXES:
        raise ValueError(f"'{value}' is not a mesh file; expected one of {', '.join(MESH_FILE_SUFFIXES)}")
    return value


class ImportRecord(_Strict):
    """How ``agile task new`` made the geometry (what it read, what it derived); re-run it to change these."""

    part_file: str = Field(description="the part's CAD file as given, copied under cad/")
    insert_file: str
    units: Literal["mm", "m"]
    units_derived: bool = Field(description="true when the units were guessed from the size (--units auto)")
    axis_cad: list[float] = Field(min_length=3, max_length=3, description="assembly axis in the CAD frame (insert leaves along it)")
    axis_derived: bool
    assembled_pose: list[float] | None = Field(default=None, description="--assembled-pose as given (file units, degrees)")
    clearance_measured_mm: float | None = Field(default=None, description="diametral clearance measured between the meshes")
    seat_gap_mm: float = Field(default=0.0, description="the assembled pose sits this far above the CAD placement along the axis")
    seat_below_cad_mm: float = Field(default=0.0, ge=0, description="the part stops the insert this far past its CAD "
                                     "placement (0: it rests there; .inf: nothing stops it, a through fit)")
    step_tolerance_mm: float = Field(description="STEP tessellation tolerance (linear deflection)")
    decomposition: Decomposition
    hull_tolerance_mm: float = Field(description="how far a part hull may reach into the insert's channel (mean depth)")
    hull_penetration_mm: float = Field(description="deepest penetration MuJoCo reports along the extraction path")
    hull_penetration_assembled_mm: float = Field(description="deepest penetration at the assembled pose")
    repairs: list[str] = Field(default_factory=list)
    T_cad_part: list[list[float]] = Field(description="(4, 4) the part frame in the CAD frame, metres")


class MeshGeometry(_Strict):
    """The ``geometry:`` section of a task made from CAD files (lengths in mm, files relative to the task folder)."""

    kind: Literal["mesh"]
    part_mesh: str = Field(description="the part in the part frame, metres (origin at the mouth, +z out of the part)")
    insert_mesh: str = Field(description="the insert in the object frame, metres (origin at its tip, +z to its held end)")
    part_hulls: list[str] = Field(min_length=1, description="convex pieces of the part (what collides)")
    insert_hulls: list[str] = Field(min_length=1, description="convex pieces of the insert")
    assembled_depth_mm: float = Field(description="the insert's tip below the mouth when assembled")
    insert_length_mm: float = Field(gt=0, description="tip to held end")
    clearance_mm: float = Field(gt=0, allow_inf_nan=False, description="diametral clearance of the fit")
    source: ImportRecord | None = None

    @field_validator("part_mesh", "insert_mesh")
    @classmethod
    def _one(cls, v: str) -> str:
        return _inside_path(v)

    @field_validator("part_hulls", "insert_hulls")
    @classmethod
    def _many(cls, v: list[str]) -> list[str]:
        return [_inside_path(p) for p in v]


def mesh_geom(name: str, body: str, mesh_file: Path) -> dict:
    return {"name": name, "body": body, "type": "mesh", "mesh_file": str(mesh_file), "size_m": [],
            "pos_m": [0.0, 0.0, 0.0], "quat_wxyz": [1.0, 0.0, 0.0, 0.0]}


def mesh_task(g: MeshGeometry, data_dir: Path) -> TaskGeometry:
    geoms = []
    for body, field, files in (("part", "part_hulls", g.part_hulls), ("object", "insert_hulls", g.insert_hulls)):
        for i, rel in enumerate(files):
            path = resolve_inside(Path(data_dir) / "task.yaml", rel, f"geometry.{field}[{i}]")
            geoms.append(mesh_geom(f"{body}_hull{i}", body, path))
    for field in ("part_mesh", "insert_mesh"):
        resolve_inside(Path(data_dir) / "task.yaml", getattr(g, field), f"geometry.{field}")
    # `task new` puts the assembled pose seat_gap above the CAD placement and measured how much farther in the
    # part stops the insert (a hand-written mesh task without the record: it rests at the assembled pose).
    seat_gap_mm = g.source.seat_gap_mm + g.source.seat_below_cad_mm if g.source is not None else 0.0
    return TaskGeometry(geoms, np.array([0.0, 0.0, -g.assembled_depth_mm * 1e-3]), g.insert_length_mm * 1e-3,
                        g.clearance_mm * 1e-3, seat_gap_m=seat_gap_mm * 1e-3)


class Kind:
    """The ``mesh`` task kind."""

    name = "mesh"
    geometry_model = MeshGeometry

    def build(self, geometry: MeshGeometry, data_dir: Path) -> TaskGeometry:
        return mesh_task(geometry, data_dir)
