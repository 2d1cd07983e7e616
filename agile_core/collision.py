"""Batched MuJoCo collision checks: many object poses against the part in one call.

One MjModel holds ``n`` copies of (part, free object) on a grid 1 m apart;
writing all object poses into ``qpos`` and running ``mj_kinematics`` +
``mj_collision`` once checks every copy in C, so the per-pose Python overhead
is paid once per batch instead of once per pose. MuJoCo decides penetration;
we only read the signed contact distances back per copy.
"""

from __future__ import annotations

import json

import numpy as np
import mujoco

from agile_core.task_scene import copy_offsets_m, scene_xml


# Compiling the copies costs about quadratic time in their number, so one
# model holds at most this many and larger batches are checked in chunks.
MAX_COPIES = 256
MAX_GEOMS = 2816  # ... and at most this many geoms (a task of CAD hulls has many per copy)
_MODELS: dict[tuple[str, str, int], mujoco.MjModel] = {}


def geoms_key(geoms: list[dict]) -> str:
    """The geoms' exact values as text: a cache key for what is computed from a task's geometry."""
    return json.dumps(geoms, sort_keys=True, default=lambda v: np.asarray(v).tolist())


def _model(name: str, geoms: list[dict], n: int) -> mujoco.MjModel:
    # Keyed by the geoms' exact values, not the scene text: writing the 256-copy XML costs 40 ms,
    # and every evaluation during training builds a collider.
    key = (name, geoms_key(geoms), n)
    if key not in _MODELS:  # compiled models are reused by every env/evaluation of the task
        _MODELS[key] = mujoco.MjModel.from_xml_string(scene_xml(name, geoms, n_copies=n))
    return _MODELS[key]


class BatchCollider:
    """Signed penetration depth of ``n`` object poses in the part frame."""

    def __init__(self, geoms: list[dict], n: int, name: str = "task"):
        self.n = n
        self.chunk = min(n, MAX_COPIES, max(1, MAX_GEOMS // max(1, len(geoms))))
        self.model = _model(name, geoms, self.chunk)
        self.data = mujoco.MjData(self.model)
        self.offsets_m = copy_offsets_m(self.chunk)  # (chunk, 3)
        # Free joints are numbered by copy, 7 qpos each (pos, quat wxyz).
        self._qpos = self.data.qpos.reshape(self.chunk, 7)
        body_copy = np.full(self.model.nbody, -1)
        for i in range(self.chunk):
            s = "" if self.chunk == 1 else f"_{i}"
            body_copy[self.model.body(f"object{s}").id] = i
        self._geom_copy = body_copy[self.model.geom_bodyid]  # (ngeom,) copy of an object geom, else -1

    def min_distance_m(self, pos_m: np.ndarray, quat_wxyz: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """(n,) smallest signed contact distance per pose (0 if not touching, < 0 penetrating).

        ``pos_m`` (n, 3) is the object-frame origin (tip) in the part frame,
        ``quat_wxyz`` (n, 4) its orientation. With ``active`` (n,) bool only
        those poses are checked (the others return 0 and their copies are
        parked far from the part, which MuJoCo's broad phase skips); a pose
        is always checked in its own copy, so its distance is the same bit
        for bit as without the mask.
        """
        pos_m, quat_wxyz = np.asarray(pos_m, dtype=float), np.asarray(quat_wxyz, dtype=float)
        out = np.zeros(len(pos_m))
        for start in range(0, len(pos_m), self.chunk):
            stop = min(start + self.chunk, len(pos_m))
            if active is None:
                out[start:stop] = self._check(pos_m[start:stop], quat_wxyz[start:stop])
            elif active[start:stop].any():
                out[start:stop] = self._check(pos_m[start:stop], quat_wxyz[start:stop], active[start:stop])
        return out

    def deepest_contact(self, pos_m: np.ndarray, quat_wxyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per pose, the deepest contact: ((n,) signed distance, 0 if none; (n, 3) its unit normal, the
        direction the part pushes the object in, part frame; zero if none)."""
        pos_m, quat_wxyz = np.asarray(pos_m, dtype=float), np.asarray(quat_wxyz, dtype=float)
        dist, normal = np.zeros(len(pos_m)), np.zeros((len(pos_m), 3))
        for start in range(0, len(pos_m), self.chunk):
            stop = min(start + self.chunk, len(pos_m))
            k = stop - start
            self._place(pos_m[start:stop], quat_wxyz[start:stop])
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_collision(self.model, self.data)
            ncon = self.data.ncon
            if not ncon:
                continue
            c = self.data.contact
            geom = c.geom[:ncon]
            obj_first = self._geom_copy[geom[:, 0]] >= 0
            copy = np.where(obj_first, self._geom_copy[geom[:, 0]], self._geom_copy[geom[:, 1]])
            # MuJoCo's normal points from geom1 to geom2: the part pushes the object along it when geom2 is the object.
            n = np.where(obj_first[:, None], -1.0, 1.0) * c.frame[:ncon, :3]
            order = np.argsort(-c.dist[:ncon], kind="stable")  # deepest last: it wins the scatter below
            d, nn = np.zeros(self.chunk), np.zeros((self.chunk, 3))
            d[copy[order]] = np.minimum(c.dist[:ncon][order], 0.0)
            nn[copy[order]] = n[order]
            dist[start:stop], normal[start:stop] = d[:k], nn[:k]
        return dist, normal

    def _place(self, pos_m: np.ndarray, quat_wxyz: np.ndarray) -> None:
        """Poses into the first copies; unused copies (a last chunk) park far above their part."""
        k = len(pos_m)
        self._qpos[:k, :3] = pos_m + self.offsets_m[:k]
        self._qpos[:k, 3:] = quat_wxyz
        self._park(np.arange(k, self.chunk))

    def _park(self, copies: np.ndarray) -> None:
        """These copies' objects 0.5 m above their part, where MuJoCo's broad phase pairs nothing."""
        self._qpos[copies, :3] = self.offsets_m[copies] + [0.0, 0.0, 0.5]
        self._qpos[copies, 3:] = [1.0, 0.0, 0.0, 0.0]

    def _check(self, pos_m: np.ndarray, quat_wxyz: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        k = len(pos_m)
        self._place(pos_m, quat_wxyz)
        if active is not None:  # the copies of the poses not asked for park too
            self._park(np.flatnonzero(~active))
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)
        out = np.zeros(self.chunk)
        ncon = self.data.ncon
        if ncon:
            c = self.data.contact
            geom = c.geom[:ncon]  # (ncon, 2)
            copy = np.maximum(self._geom_copy[geom[:, 0]], self._geom_copy[geom[:, 1]])
            np.minimum.at(out, copy, c.dist[:ncon])
        return out[:k]
