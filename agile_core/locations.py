"""Where the project's data folders live (robots/, tasks/)."""

import os
from pathlib import Path

# The package sits at the project root in a source checkout / editable install.
PROJECT_ROOT = Path(os.environ.get("AGILE_HOME", Path(__file__).resolve().parents[1]))
