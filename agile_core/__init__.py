"""agile: learn robot assembly tasks and assign each to the best robot.

``agile_core.allocate(...)`` is the one-call Python API mirroring ``agile allocate``
(see :mod:`agile_core.cell`); it is imported lazily so that ``import
agile_core`` stays cheap for the CLI's listings.
"""

__version__ = "0.1.0"
__all__ = ["allocate", "Cell"]


def __getattr__(name):
    if name in __all__:
        from agile_core import cell as pipeline

        return getattr(pipeline, name)
    raise AttributeError(f"module 'agile_core' has no attribute {name!r}")
