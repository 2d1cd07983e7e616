"""Robot-model plugin: robosuite's arms, with pinocchio kinematics from robosuite's own MJCF."""

from __future__ import annotations

from agile_core.hookspecs import hookimpl
from agile_robosuite.catalog import CATALOG  # model facts only; no robosuite/pinocchio import

def _factory(spec):
    # Imported lazily: listing robots must not pay for robosuite/pinocchio imports.
    from agile_robosuite.model import RobosuiteRobot

    return RobosuiteRobot(spec)


@hookimpl
def agile_register_robot_models(register):
    register("robosuite", list(CATALOG), _factory)
