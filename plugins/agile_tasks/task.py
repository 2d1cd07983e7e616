"""An assembly task backed by a folder ``tasks/<name>/`` (task.yaml, policy.pt, nominal.npz)."""

from __future__ import annotations

import hashlib
from functools import cached_property
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from agile_core.errors import ConfigError
from agile_core.interfaces import NominalPath, TaskGeometry
from agile_core.task_file import EnvSettings, PPOSettings, TaskSpec, load_task_spec

POLICY_FILE = "policy.pt"
NOMINAL_FILE = "nominal.npz"


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class AssemblyTask:
    """A task folder: follows :class:`agile_core.interfaces.LearnableTask`.

    The spec is read lazily so that listing tasks never fails on a broken
    task.yaml; the first use raises a one-line ConfigError naming the file.
    ``kinds`` are the registered task kinds (default: the built-in ones).
    """

    def __init__(self, data_dir: Path, kinds: Mapping[str, Any] | None = None):
        self.data_dir = Path(data_dir)
        self.name = self.data_dir.name
        if kinds is None:
            from agile_tasks.kinds import KINDS

            kinds = {k.name: k for k in KINDS}
        self._kinds = kinds

    def __repr__(self) -> str:
        return f"AssemblyTask({self.name!r}, {str(self.data_dir)!r})"

    @cached_property
    def _loaded(self) -> tuple[TaskSpec, Any]:
        spec, geometry = load_task_spec(self.data_dir / "task.yaml", self._kinds)
        if spec.name != self.name:
            raise ConfigError(
                f"{self.data_dir / 'task.yaml'}: name '{spec.name}' must match its folder name '{self.name}'"
            )
        return spec, geometry

    @property
    def spec(self) -> TaskSpec:
        return self._loaded[0]

    @property
    def geometry_spec(self) -> Any:
        """The ``geometry:`` section validated by its task kind's model."""
        return self._loaded[1]

    @cached_property
    def geometry(self) -> TaskGeometry:
        kind = self._kinds[self.spec.kind]
        geometry = kind.build(self.geometry_spec, self.data_dir)
        if not isinstance(geometry, TaskGeometry) or not geometry.geoms:
            raise ConfigError(f"{self.data_dir / 'task.yaml'}: task kind '{kind.name}' built no geometry "
                              f"({type(geometry).__name__}); expected a TaskGeometry with geoms")
        for g in geometry.geoms:  # dimensions that are each valid can still leave no material (a wall < 0)
            size = np.asarray(g.get("size_m", []), dtype=float)
            if g.get("type") == "mesh":  # size_m is unused: the mesh file is the shape
                pass
            elif not (size.size and np.all(np.isfinite(size)) and np.all(size > 0)):
                raise ConfigError(
                    f"{self.data_dir / 'task.yaml'}: geometry: these dimensions give geom '{g.get('name')}' the size "
                    f"{[float(f'{v:.4g}') for v in size]} m; every size must be > 0: check the geometry's mm values"
                )
            if not np.all(np.isfinite(np.asarray(g.get("pos_m", [0, 0, 0]), dtype=float))):
                raise ConfigError(f"{self.data_dir / 'task.yaml'}: geometry: geom '{g.get('name')}' has a "
                                  "non-finite position; check the geometry's mm values")
        return geometry

    # -- the Task API --------------------------------------------------------
    @property
    def kind(self) -> str:
        return self.spec.kind

    @property
    def description(self) -> str:
        return self.spec.description

    def geoms(self) -> list[dict]:
        """Geoms of the part and the insertion object, each in its body frame (see agile_core.interfaces.Geom)."""
        return [dict(g) for g in self.geometry.geoms]

    @property
    def assembled_pos_m(self) -> np.ndarray:
        """(3,) object tip in the part frame when assembled."""
        return self.geometry.assembled_pos_m.copy()

    @property
    def T_part_assembled(self) -> np.ndarray:
        """(4, 4) object pose in the part frame when assembled."""
        T = np.eye(4)
        T[:3, 3] = self.geometry.assembled_pos_m
        return T

    @property
    def T_object_grasp(self) -> np.ndarray:
        """(4, 4) grasp frame in the object frame: at the held end, +z toward the tip."""
        T = np.diag([1.0, -1.0, -1.0, 1.0])  # 180 deg about x
        T[2, 3] = self.geometry.object_length_m
        return T

    @property
    def insertion_axis(self) -> np.ndarray:
        """(3,) unit axis in the part frame; assembly moves the object along its negative."""
        return np.array([0.0, 0.0, 1.0])

    @property
    def clearance_m(self) -> float:
        """Diametral clearance of the fit (m)."""
        return float(self.geometry.clearance_m)

    @property
    def spins_tool(self) -> bool:
        """A threaded task: the tool spins the object about its axis."""
        return self.geometry.thread_pitch_m is not None

    @property
    def success_tolerance_m(self) -> float:
        return self.spec.env.goal_tolerance_mm * 1e-3

    @property
    def seat_gap_m(self) -> float:
        return float(self.geometry.seat_gap_m)

    @property
    def goal_cloud_box_m(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo (3,), hi (3,)) of the goal cloud in the part frame, m."""
        gc = self.spec.goal_cloud
        c = np.asarray(gc.center_mm) * 1e-3
        h = np.asarray(gc.half_extent_mm) * 1e-3
        return c - h, c + h

    @property
    def env(self) -> EnvSettings:
        return self.spec.env

    @property
    def ppo(self) -> PPOSettings:
        return self.spec.ppo

    @property
    def thread_pitch_m(self) -> float | None:
        """Axial advance per turn (m) for screwing tasks, else None."""
        return self.geometry.thread_pitch_m

    @property
    def thread_tolerance_m(self) -> float:
        """Axial displacement off the helix tolerated while the thread is engaged (m)."""
        return self.geometry.thread_tolerance_m

    @property
    def unscrew_sign(self) -> float:
        """Sign of the rotation about +z that unscrews (+1 right-hand thread)."""
        return self.geometry.unscrew_sign

    @property
    def policy_path(self) -> Path:
        return self.data_dir / POLICY_FILE

    @property
    def nominal_file(self) -> Path:
        return self.data_dir / NOMINAL_FILE

    def nominal_path(self) -> NominalPath:
        """The shipped assembly path (frame "part", start -> assembled), checked against the shipped policy."""
        if not self.nominal_file.is_file():
            raise ConfigError(
                f"{self.nominal_file}: no nominal path for task '{self.name}'; "
                f"run `agile learn {self.name} --install` (writes {POLICY_FILE} and {NOMINAL_FILE} here)"
            )
        try:
            path = NominalPath.load(self.nominal_file)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user problem
            raise ConfigError(f"{self.nominal_file}: not a nominal path file ({type(exc).__name__}: {exc})") from None
        if path.task != self.name:
            raise ConfigError(f"{self.nominal_file}: nominal path is for task '{path.task}', not '{self.name}'")
        if self.policy_path.is_file() and file_sha256(self.policy_path) != path.policy_sha256:
            raise ConfigError(
                f"{self.nominal_file}: stale nominal path (policy sha256 differs from {self.policy_path}); "
                f"regenerate with `agile learn {self.name} --resume --frames 0 --install`"
            )
        return path
