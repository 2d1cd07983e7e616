"""Robot-model plugin: robosuite's arms, with pinocchio kinematics from robosuite's own MJCF."""

from __future__ import annotations

from agile_core.hookspecs import hookimpl

# YAML model name -> folder under robosuite/models/assets/robots/ (single-arm manipulators).
MODELS = {
    "Panda": "panda",
    "UR5e": "ur5e",
    "IIWA": "iiwa",
    "Sawyer": "sawyer",
    "Jaco": "jaco",
    "Kinova3": "kinova3",
}


def _factory(spec):
    # Imported lazily: listing robots must not pay for robosuite/pinocchio imports.
    from agile_robosuite.model import RobosuiteRobot

    return RobosuiteRobot(spec)


@hookimpl
def agile_register_robot_models(register):
    register("robosuite", list(MODELS), _factory)
