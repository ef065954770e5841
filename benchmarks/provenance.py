"""What a benchmark's JSON records about the machine it ran on (docs/generate.py prints it)."""
from __future__ import annotations

import os
import platform


def machine() -> dict:
    """Python version, platform, CPU count and the 1, 5 and 15 minute load averages at the call."""
    return {"python": platform.python_version(), "platform": platform.platform(), "cpus": os.cpu_count(),
            "load_average": list(os.getloadavg())}
