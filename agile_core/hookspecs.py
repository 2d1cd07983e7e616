"""Every hook a plugin can implement, in one place.

Plugins are registered under the pluggy project name ``agile`` and discovered
through the entry-point group ``agile`` (the built-ins in ``plugins/`` use the
same group as third-party packages), plus ``*.py`` drop-ins from the folders
in ``AGILE_PLUGINS_PATH``.
"""

import pluggy

hookspec = pluggy.HookspecMarker("agile")
hookimpl = pluggy.HookimplMarker("agile")


@hookspec
def agile_register_task_kinds(register):
    """Register task kinds: the families of geometry a task.yaml can name as ``geometry.kind``.

    Called once when the registry is first built, before
    ``agile_register_tasks``. Call ``register(kind)`` with an object following
    :class:`agile_core.interfaces.TaskKind` (``name`` unique across plugins).
    Returns nothing.
    """


@hookspec
def agile_register_tasks(register, kinds):
    """Register assembly tasks.

    Called once when the registry is first built, after the task kinds. Call
    ``register(task)`` for every task the plugin provides; ``task`` follows
    :class:`agile_core.interfaces.Task` (``name`` unique across plugins).
    ``kinds`` is the read-only mapping {kind name: TaskKind} of every
    registered kind, for plugins that build tasks from task.yaml files
    (implementations may leave the argument out). Returns nothing.
    """


@hookspec
def agile_register_robot_models(register):
    """Register robot-model families that robot YAML files can name.

    Called once when the registry is first built. Call
    ``register(family, models, factory)`` where ``family`` is the prefix used
    in a YAML ``model:`` field (``robosuite`` in ``robosuite:Panda``),
    ``models`` the model names it provides and ``factory(spec)`` builds a
    :class:`agile_core.interfaces.RobotModel` from a validated
    :class:`agile_core.robot_spec.RobotSpec`. Returns nothing.
    """


@hookspec
def agile_register_evaluators(register):
    """Register robot evaluators.

    Called once when the registry is first built. Call
    ``register(name, factory)``; ``factory(**options)`` returns an object
    following :class:`agile_core.interfaces.Evaluator`. The options a user
    passes (``-o KEY=VALUE``) are checked against the factory's keyword
    parameters (and their annotations) before it is called. Returns nothing.
    """


@hookspec
def agile_register_commands(app):
    """Add sub-commands to the ``agile`` command line.

    Called once when the CLI is built, with the root ``typer.Typer`` app.
    Returns nothing.
    """


@hookspec(firstresult=True)
def agile_nominal_from_policy(task, policy_file):
    """Roll out a policy file of ``task`` and return the reversed rollout as a NominalPath (frame "part").

    Called by ``agile allocate --policy FILE``; the first plugin that returns a
    path wins (the learning plugin implements it). Return None if the file is
    not yours; raise AgileError with the file name if it is yours and broken.
    """
