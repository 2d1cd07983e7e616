"""The built-in task kinds, one module each (registered by the ``tasks`` plugin)."""

from agile_tasks.kinds import connector, peg, screw

KINDS = [peg.Kind(), screw.Kind(), connector.Kind()]
