"""agile: learn robot assembly tasks and assign each to the best robot."""

__version__ = "0.1.0"
