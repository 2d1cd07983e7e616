"""One error family for everything a user can get wrong.

A message names the bad value, the valid choices and the fix; the CLI prints
it as one line (exit 1) without a traceback.
"""

from __future__ import annotations

from typing import Iterable


def shown(value: object, limit: int = 60) -> str:
    """User-supplied text for a one-line message: control characters escaped, long text cut to ``limit``."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(value))
    return text if len(text) <= limit else text[: limit - 3] + "..."


class AgileError(Exception):
    """Base of every error agile raises on purpose."""


class ConfigError(AgileError):
    """A user-written file (robot YAML, task YAML, policy) is invalid."""


class UnknownNameError(AgileError):
    """A task, robot, model or evaluator name that is not registered."""

    @classmethod
    def of(cls, what: str, name: object, available: Iterable[str], *, context: str = "",
           none: str = "none", hint: str = "") -> "UnknownNameError":
        """``unknown WHAT 'name'[ CONTEXT]; available: a, b[; HINT]`` — the one wording for every registry."""
        choices = ", ".join(sorted(str(a) for a in available)) or none
        return cls(f"{context}unknown {what} '{shown(name)}'; available: {choices}" + (f"; {hint}" if hint else ""))


class UsageError(AgileError):
    """A command-line value that does not parse; the CLI exits 2."""


class PluginError(AgileError):
    """A plugin broke its contract (raised, returned the wrong type or shape); the message names the plugin."""


class AgileWarning(UserWarning):
    """A likely user mistake that still loads (a path variable naming no folder): a plugin's
    ``warnings.warn(AgileWarning(...))`` while registering becomes a one-line ``warning:`` of every command."""
