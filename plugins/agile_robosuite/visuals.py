"""Robot shapes for recordings: robosuite's collision geometry placed by pinocchio.

Collision meshes (one STL per link) rather than the visual OBJ sets: a
recording of three robots stays a few MB instead of a hundred. A collision
geom that is a primitive (Sawyer's are spheres and cylinders, UR5e has a box)
is drawn as that primitive, in MuJoCo size semantics (``shapes``), so every
robosuite arm has a body in the recording.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin

MESH_SUFFIXES = (".stl", ".obj")


@lru_cache(maxsize=None)
def _geometry(xml: str, model: pin.Model) -> pin.GeometryModel:
    return pin.buildGeomFromMJCF(model, xml, pin.GeometryType.COLLISION)


def primitive_shape(geometry) -> dict | None:
    """A coal primitive -> ``{"type", "size_m"}`` (MuJoCo size semantics), or None if it is none of them."""
    kind = type(geometry).__name__
    if kind == "Sphere":
        return {"type": "sphere", "size_m": [float(geometry.radius)]}
    if kind == "Cylinder":
        return {"type": "cylinder", "size_m": [float(geometry.radius), float(geometry.halfLength)]}
    if kind == "Capsule":
        return {"type": "capsule", "size_m": [float(geometry.radius), float(geometry.halfLength)]}
    if kind == "Box":
        return {"type": "box", "size_m": [float(v) for v in geometry.halfSide]}
    return None


@dataclass
class RobotVisuals:
    """``names`` (k,), ``mesh_paths`` (k,) a mesh file or None, ``shapes`` (k,) a primitive or None."""

    names: list[str]
    mesh_paths: list[str | None]
    shapes: list[dict | None]
    _model: pin.Model
    _geom: pin.GeometryModel
    _ids: list[int]
    T_world_base: np.ndarray  # (4, 4)

    def placements(self, q: np.ndarray) -> np.ndarray:
        """(dof,) -> (k, 4, 4) T_world_geom; (0, 4, 4) for a robot with nothing to draw."""
        if not self._ids:
            return np.zeros((0, 4, 4))
        data = self._model.createData()
        gdata = pin.GeometryData(self._geom)
        pin.forwardKinematics(self._model, data, np.asarray(q, dtype=float))
        pin.updateGeometryPlacements(self._model, data, self._geom, gdata)
        return np.stack([self.T_world_base @ gdata.oMg[i].homogeneous for i in self._ids])


def robot_visuals(kin, T_world_base: np.ndarray) -> RobotVisuals:
    """Collision meshes and primitives of the arm whose pinocchio model is ``kin.model`` (from ``kin.mjcf_path``)."""
    geom = _geometry(str(kin.mjcf_path), kin.model)
    ids, names, paths, shapes = [], [], [], []
    for i, g in enumerate(geom.geometryObjects):
        if g.meshPath and g.meshPath.lower().endswith(MESH_SUFFIXES):
            mesh, shape = g.meshPath, None
        else:
            mesh, shape = None, primitive_shape(g.geometry)
            if shape is None:
                continue
        ids.append(i)
        names.append(g.name)
        paths.append(mesh)
        shapes.append(shape)
    return RobotVisuals(names, paths, shapes, kin.model, geom, ids, np.asarray(T_world_base, dtype=float))
