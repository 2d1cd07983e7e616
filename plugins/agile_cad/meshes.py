"""Reading a product's mesh files (STL, OBJ through trimesh; STEP through OCCT) and repairing what can be repaired.

Every problem is a one-line :class:`MeshError` naming the file and the check
that failed. Vertices come back in the file's own units; :mod:`agile_cad.units`
turns them into metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agile_core.errors import ConfigError

MESH_SUFFIXES = (".stl", ".obj")
STEP_SUFFIXES = (".step", ".stp")
SUFFIXES = MESH_SUFFIXES + STEP_SUFFIXES


class MeshError(ConfigError):
    """A CAD or mesh file that cannot become task geometry."""


def need_cad_extra():
    """The optional dependencies, with the fix if they are missing."""
    try:
        import trimesh  # noqa: F401
    except ImportError:
        raise MeshError("`agile task new` needs the cad extra: pip install 'agile-robotics[cad]' "
                        "(trimesh, coacd, cadquery-ocp, manifold3d)") from None


@dataclass
class LoadedMesh:
    """A closed triangle mesh read from ``path`` (file units) and what repairing it did."""

    path: Path
    vertices: np.ndarray  # (v, 3) file units
    faces: np.ndarray  # (f, 3) int
    repairs: list[str] = field(default_factory=list)

    def trimesh(self):
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=False)


def _read_step(path: Path, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Tessellate every face of a STEP file: (vertices (v, 3) in mm, faces (f, 3)).

    ``tolerance`` is the linear deflection in mm (the largest distance between
    the true surface and its triangles); OCCT reads STEP in millimetres.
    """
    from OCP.BRep import BRep_Tool
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise MeshError(f"{path}: not a readable STEP file (OCCT could not parse it)")
    reader.TransferRoots()
    shape = reader.OneShape()
    if shape is None or shape.IsNull():
        raise MeshError(f"{path}: the STEP file holds no shape")
    BRepMesh_IncrementalMesh(shape, float(tolerance), False, 0.35, True)
    verts, faces, offset = [], [], 0
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        face = TopoDS.Face(explorer.Current())
        loc = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, loc)
        explorer.Next()
        if tri is None:
            continue
        trsf = loc.Transformation()
        nodes = np.array([(lambda p: (p.X(), p.Y(), p.Z()))(tri.Node(i).Transformed(trsf))
                          for i in range(1, tri.NbNodes() + 1)])
        tris = np.array([tri.Triangle(i).Get() for i in range(1, tri.NbTriangles() + 1)], dtype=np.int64) - 1
        if face.Orientation() == TopAbs_REVERSED:
            tris = tris[:, ::-1]
        verts.append(nodes)
        faces.append(tris + offset)
        offset += len(nodes)
    if not faces:
        raise MeshError(f"{path}: the STEP file has no faces to tessellate (a wire or point model?)")
    return np.vstack(verts), np.vstack(faces)


def read_mesh(path: Path, *, step_tolerance_mm: float = 0.01) -> LoadedMesh:
    """Read and repair one STL/OBJ/STEP file; raises MeshError naming the file and the failed check."""
    need_cad_extra()
    import trimesh

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise MeshError(f"{path}: unsupported extension '{path.suffix}'; supported: {', '.join(SUFFIXES)}")
    if not path.is_file():
        raise MeshError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise MeshError(f"{path}: the file is empty")
    if suffix in STEP_SUFFIXES:
        vertices, faces = _read_step(path, step_tolerance_mm)
    else:
        try:
            loaded = trimesh.load(str(path), file_type=suffix[1:], force="mesh", process=False)
        except Exception as exc:  # noqa: BLE001 - every parser failure is the same user problem
            raise MeshError(f"{path}: not a readable {suffix[1:].upper()} file "
                            f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'no detail'})") from None
        if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
            raise MeshError(f"{path}: not a readable {suffix[1:].upper()} file (no triangles in it)")
        vertices, faces = np.asarray(loaded.vertices, dtype=float), np.asarray(loaded.faces, dtype=np.int64)
    if not np.all(np.isfinite(vertices)):
        raise MeshError(f"{path}: the mesh has non-finite vertex coordinates (a corrupt file?)")
    return repair(LoadedMesh(path, vertices, faces))


def repair(mesh: LoadedMesh) -> LoadedMesh:
    """Merge duplicate vertices and close seams, drop degenerate faces, fix winding, fill small holes.

    What trimesh cannot repair (an open surface with large holes, a shell
    with no volume) is a MeshError that says so.
    """
    import trimesh

    path = mesh.path
    m = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    notes = []
    n_v = len(m.vertices)
    extent = float(np.max(m.extents)) if len(m.vertices) else 0.0
    if not extent > 0:
        raise MeshError(f"{path}: the mesh has no volume (all vertices coincide)")
    # Vertices closer than 1e-6 of the part's size are one vertex: duplicated vertices and
    # hairline seams of a file written face by face.
    digits = max(0, int(np.ceil(-np.log10(extent * 1e-6))))
    m.merge_vertices(digits_vertex=digits)
    if len(m.vertices) < n_v:
        notes.append(f"merged {n_v - len(m.vertices)} duplicate vertices")
    n_f = len(m.faces)
    m.update_faces(m.nondegenerate_faces(height=extent * 1e-9))
    m.update_faces(m.unique_faces())
    m.remove_unreferenced_vertices()
    if len(m.faces) < n_f:
        notes.append(f"dropped {n_f - len(m.faces)} degenerate or duplicate faces")
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            hull_volume = float(m.convex_hull.volume)
    except Exception:  # noqa: BLE001 - qhull refuses flat point sets: no volume
        hull_volume = 0.0
    if not hull_volume > 1e-9 * extent**3:
        raise MeshError(f"{path}: the mesh has no volume (its vertices lie in a plane or on a line)")
    if not m.is_watertight:
        open_edges = _open_edges(m)
        trimesh.repair.fill_holes(m)
        if m.is_watertight:
            notes.append(f"filled holes bounded by {open_edges} open edges")
        else:
            left = _open_edges(m)
            raise MeshError(
                f"{path}: not a closed surface: {left} open edges remain after merging vertices and filling "
                f"small holes (trimesh cannot close larger gaps); export the part as a closed solid"
            )
    if not m.is_winding_consistent:
        raise MeshError(f"{path}: faces are not consistently oriented (a non-manifold or self-overlapping "
                        f"surface trimesh cannot repair); export the part as a single closed solid")
    if m.volume < 0:
        m.invert()
        notes.append("turned the faces outward (the file's normals pointed in)")
    trimesh.repair.fix_normals(m)
    if not m.volume > 1e-9 * extent**3:
        raise MeshError(f"{path}: the mesh has no volume (a flat or zero-thickness surface, "
                        f"volume {m.volume:.3g} in file units)")
    return LoadedMesh(path, np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64),
                      mesh.repairs + notes)


def _open_edges(m) -> int:
    from trimesh.grouping import group_rows

    return len(group_rows(m.edges_sorted, require_count=1))
