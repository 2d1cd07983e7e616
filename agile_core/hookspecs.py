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
def agile_register_tasks(register):
    """Register assembly tasks.

    Called once when the registry is first built. Call
    ``register(task)`` for every task the plugin provides; ``task`` follows
    :class:`agile_core.interfaces.Task` (a ``name`` attribute, unique across
    plugins). Returns nothing.
    """


@hookspec
def agile_register_robot_models(register):
    """Register robot-model families that robot YAML files can name.

    Called once when the registry is first built. Call
    ``register(family, models, factory)`` where ``family`` is the prefix used
    in a YAML ``model:`` field (``robosuite`` in ``robosuite:Panda``),
    ``models`` the model names it provides and ``factory(spec)`` builds a
    :class:`agile_core.interfaces.RobotModel` from a validated
    :class:`agile_core.spec.RobotSpec`. Returns nothing.
    """


@hookspec
def agile_register_evaluators(register):
    """Register robot evaluators.

    Called once when the registry is first built. Call
    ``register(name, factory)``; ``factory(**options)`` returns an object
    following :class:`agile_core.interfaces.Evaluator`. Returns nothing.
    """


@hookspec
def agile_register_commands(app):
    """Add sub-commands to the ``agile`` command line.

    Called once when the CLI is built, with the root ``typer.Typer`` app.
    Returns nothing.
    """
