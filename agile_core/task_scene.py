"""MJCF text for a task's geoms: one scene, or many copies for batched collision checks (pure)."""

from __future__ import annotations

import numpy as np

# Copies of the scene sit on a grid this far apart, so the broad phase never
# pairs one copy's object with another copy's part.
COPY_SPACING_M = 1.0


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _geom_xml(g: dict, suffix: str, rgba: str) -> str:
    # Geoms of copies stay unnamed: MuJoCo's name check grows quadratically (the 256-copy peg scene
    # compiled in 1.3 s with geom names, 0.6 s without; nothing looks a copy's geom up by name).
    name = f'name="{g["name"]}" ' if not suffix else ""
    if g["type"] == "mesh":  # the asset is declared once (mesh_assets_xml); MuJoCo collides its convex hull
        return (f'<geom {name}type="mesh" mesh="{g["name"]}" pos="{_fmt(g.get("pos_m", (0, 0, 0)))}" '
                f'quat="{_fmt(g.get("quat_wxyz", (1, 0, 0, 0)))}" rgba="{rgba}"/>')
    return (
        f'<geom {name}type="{g["type"]}" size="{_fmt(g["size_m"])}" '
        f'pos="{_fmt(g["pos_m"])}" quat="{_fmt(g["quat_wxyz"])}" rgba="{rgba}"/>'
    )


def mesh_assets_xml(geoms: list[dict]) -> str:
    """``<asset>`` with one mesh per mesh geom (named like the geom, shared by every copy; from its file or its
    inline ``vertices_m``), or ""."""
    meshes = "".join(f'<mesh name="{g["name"]}" vertex="{_fmt(np.ravel(g["vertices_m"]))}"/>' if "vertices_m" in g
                     else f'<mesh name="{g["name"]}" file="{g["mesh_file"]}"/>' for g in geoms if g["type"] == "mesh")
    return f"<asset>{meshes}</asset>" if meshes else ""


def mesh_vertices_m(mesh_file: str) -> np.ndarray:
    """(k, 3) vertices of an STL/OBJ in its file's coordinates, as MuJoCo reads it."""
    import mujoco

    from agile_core.geometry import matrix_from_pos_quat

    m = mujoco.MjModel.from_xml_string(f'<mujoco><asset><mesh name="m" file="{mesh_file}"/></asset></mujoco>')
    # MuJoCo stores the vertices in the mesh's inertial frame and the file frame's offset beside them.
    T = matrix_from_pos_quat(m.mesh_pos[0], m.mesh_quat[0])
    return m.mesh_vert @ T[:3, :3].T + T[:3, 3]


def copy_offsets_m(n_copies: int) -> np.ndarray:
    """(n_copies, 3) world offsets of the copies (a square grid in the xy plane)."""
    side = int(np.ceil(np.sqrt(n_copies)))
    i = np.arange(n_copies)
    return np.stack([(i % side) * COPY_SPACING_M, (i // side) * COPY_SPACING_M, np.zeros(n_copies)], axis=1)


def scene_xml(name: str, geoms: list[dict], object_pos_m=(0.0, 0.0, 0.0), n_copies: int = 1) -> str:
    """MuJoCo scene: the part fixed at the origin (copy i at ``copy_offsets_m``) and a free object.

    Bodies are ``part_{i}`` (static) and ``object_{i}`` (free joint ``object_{i}_free``);
    with ``n_copies == 1`` the suffix is empty (``part``, ``object``).
    """
    part = [g for g in geoms if g["body"] == "part"]
    obj = [g for g in geoms if g["body"] == "object"]
    offsets = copy_offsets_m(n_copies)
    bodies = []
    for i in range(n_copies):
        s = "" if n_copies == 1 else f"_{i}"
        o = offsets[i]
        part_xml = "".join(_geom_xml(g, s, "0.6 0.6 0.65 1") for g in part)
        obj_xml = "".join(_geom_xml(g, s, "0.9 0.5 0.1 1") for g in obj)
        bodies.append(
            f'<body name="part{s}" pos="{_fmt(o)}">{part_xml}</body>'
            f'<body name="object{s}" pos="{_fmt(o + np.asarray(object_pos_m))}">'
            f'<freejoint name="object{s}_free"/>{obj_xml}</body>'
        )
    # Memory grows with the number of copies: each may hold a few dozen contacts.
    memory_mb = max(8, n_copies // 8)
    return (
        f'<mujoco model="{name}"><compiler angle="radian"/>'
        f'<size memory="{memory_mb}M"/>'
        '<option gravity="0 0 0" timestep="0.002"/>'
        '<default><geom margin="0" gap="0" condim="1" density="7800"/></default>'
        f'{mesh_assets_xml(geoms)}<worldbody>{"".join(bodies)}</worldbody></mujoco>'
    )
