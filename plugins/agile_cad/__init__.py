"""CAD plugin: the ``mesh`` task kind and ``agile task new`` (a task from a product's STEP, STL or OBJ files).

STL/OBJ are read with trimesh, STEP with OCCT (cadquery-ocp); the part is cut
into convex pieces with coacd so a hole stays open in MuJoCo (cached beside
the task folders). The heavy dependencies (the ``cad`` extra) are imported
only when ``agile task new`` runs; reading an imported task needs none.
"""

from __future__ import annotations

from agile_core.hookspecs import hookimpl


@hookimpl
def agile_register_task_kinds(register):
    from agile_cad.kind import Kind

    register(Kind())


@hookimpl
def agile_register_commands(app):
    from agile_cad.cli import register

    register(app)
