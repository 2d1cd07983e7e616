"""One error family for everything a user can get wrong.

A message names the bad value, the valid choices and the fix; the CLI prints
it as one line (exit 1) without a traceback.
"""


class AgileError(Exception):
    """Base of every error agile raises on purpose."""


class ConfigError(AgileError):
    """A user-written file (robot YAML, task YAML, policy) is invalid."""


class UnknownNameError(AgileError):
    """A task, robot, model or evaluator name that is not registered."""


class UsageError(AgileError):
    """A command-line value that does not parse; the CLI exits 2."""
