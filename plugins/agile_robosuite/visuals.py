"""Robot meshes for recordings: robosuite's collision meshes placed by pinocchio.

Collision meshes (one STL per link) rather than the visual OBJ sets: a
recording of three robots stays a few MB instead of a hundred.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin


@lru_cache(maxsize=None)
def _geometry(xml: str, model: pin.Model) -> pin.GeometryModel:
    return pin.buildGeomFromMJCF(model, xml, pin.GeometryType.COLLISION)


@dataclass
class RobotVisuals:
    names: list[str]
    mesh_paths: list[str]
    _model: pin.Model
    _geom: pin.GeometryModel
    _ids: list[int]
    T_world_base: np.ndarray  # (4, 4)

    def placements(self, q: np.ndarray) -> np.ndarray:
        """(dof,) -> (n_meshes, 4, 4) T_world_mesh."""
        data = self._model.createData()
        gdata = pin.GeometryData(self._geom)
        pin.forwardKinematics(self._model, data, np.asarray(q, dtype=float))
        pin.updateGeometryPlacements(self._model, data, self._geom, gdata)
        return np.stack([self.T_world_base @ gdata.oMg[i].homogeneous for i in self._ids])


def robot_visuals(kin, T_world_base: np.ndarray) -> RobotVisuals:
    """Meshes of the arm whose pinocchio model is ``kin.model`` (built from ``kin.mjcf_path``)."""
    geom = _geometry(str(kin.mjcf_path), kin.model)
    ids, names, paths = [], [], []
    for i, g in enumerate(geom.geometryObjects):
        if g.meshPath and g.meshPath.lower().endswith((".stl", ".obj")):
            ids.append(i)
            names.append(g.name)
            paths.append(g.meshPath)
    return RobotVisuals(names, paths, kin.model, geom, ids, np.asarray(T_world_base, dtype=float))
