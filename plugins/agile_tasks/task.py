"""An assembly task backed by a folder ``tasks/<name>/`` (task.yaml, policy.pt, nominal.npz)."""

from __future__ import annotations

import hashlib
from functools import cached_property
from pathlib import Path

import numpy as np

from agile_core.errors import ConfigError
from agile_core.interfaces import NominalPath
from agile_core.task_spec import TaskSpec, load_task_spec

from agile_tasks.geometry import TaskGeometry, build

POLICY_FILE = "policy.pt"
NOMINAL_FILE = "nominal.npz"


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class AssemblyTask:
    """Task API: geometry, frames, goal cloud and the shipped policy/nominal path of one task.

    The spec is read lazily so that listing tasks never fails on a broken
    task.yaml; the first use raises a one-line ConfigError naming the file.
    """

    def __init__(self, data_dir: Path, spec: TaskSpec | None = None):
        self.data_dir = Path(data_dir)
        self.name = spec.name if spec is not None else self.data_dir.name
        if spec is not None:
            self.__dict__["spec"] = spec

    def __repr__(self) -> str:
        return f"AssemblyTask({self.name!r}, {str(self.data_dir)!r})"

    @cached_property
    def spec(self) -> TaskSpec:
        spec = load_task_spec(self.data_dir / "task.yaml")
        if spec.name != self.name:
            raise ConfigError(
                f"{self.data_dir / 'task.yaml'}: name '{spec.name}' must match its folder name '{self.name}'"
            )
        return spec

    @cached_property
    def geometry(self) -> TaskGeometry:
        return build(self.spec.geometry)

    # -- the Task API --------------------------------------------------------
    @property
    def kind(self) -> str:
        return self.spec.kind

    def geoms(self) -> list[dict]:
        """Geoms of the part and the insertion object, each in its body frame (see agile_tasks.geometry)."""
        return [dict(g) for g in self.geometry.geoms]

    def mjcf_xml(self) -> str:
        """Standalone MuJoCo scene: the part at the origin and the free object at its assembled pose."""
        from agile_core.learning.scene import scene_xml

        return scene_xml(self.name, self.geometry.geoms, object_pos_m=self.assembled_pos_m)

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
                f"run `agile learn {self.name}` (writes {POLICY_FILE} and {NOMINAL_FILE})"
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
