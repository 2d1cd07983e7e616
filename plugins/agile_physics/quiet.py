"""Import robosuite without its start-up warnings (private macro file, robosuite_models, mink).

robosuite logs them through its own ``robosuite_logs`` logger while its
package is imported; they are about optional extras we do not use.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import warnings


def import_robosuite():
    """Return the ``robosuite`` module, imported with its warnings silenced."""
    import sys

    if "robosuite" in sys.modules:
        return sys.modules["robosuite"]
    os.environ.setdefault("MUJOCO_GL", "egl")
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore")
        import robosuite  # noqa: F401
        import robosuite.models.robots  # noqa: F401
    logging.getLogger("robosuite_logs").setLevel(logging.ERROR)
    return robosuite
