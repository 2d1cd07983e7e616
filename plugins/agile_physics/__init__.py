"""Physics check: execute each robot's path in MuJoCo (robosuite models) under Cartesian impedance control.

Adds ``agile simulate`` and ``agile validate`` through the
``agile_register_commands`` hook; nothing heavy is imported until a command runs.
"""

from __future__ import annotations

from agile_core.hookspecs import hookimpl


@hookimpl
def agile_register_commands(app):
    from agile_physics.cli import register

    register(app)
