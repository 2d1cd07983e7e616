"""Learning plugin: PPO (TorchRL) in the kinematic MuJoCo disassembly world of any LearnableTask.

Adds ``agile learn`` and ``agile check-policy`` through ``agile_register_commands``
and rolls policies out for ``agile allocate --policy`` through
``agile_nominal_from_policy``. torch is imported only when a command runs.
"""

from __future__ import annotations

from agile_core.hookspecs import hookimpl


@hookimpl
def agile_register_commands(app):
    from agile_learning.cli import register

    register(app)


@hookimpl
def agile_nominal_from_policy(task, policy_file):
    from agile_core.errors import AgileError
    from agile_learning.policy import file_sha256, load_policy
    from agile_learning.rollout import nominal_from_rollout

    net = load_policy(policy_file, task.name)
    try:
        return nominal_from_rollout(task, net, file_sha256(policy_file))
    except RuntimeError as exc:
        raise AgileError(f"--policy {policy_file}: {exc}") from None
