"""Where the authors' released data is: ``<checkout>/../shared`` (override: ``SPIKENAV_SHARED``).

The data is never copied into the project; code that uses it checks :func:`aldrich_dir`
and goes on without it.
"""

from __future__ import annotations

import os
from pathlib import Path


def shared_dir() -> Path:
    """The shared folder beside the checkout (it may not exist)."""
    env = os.environ.get("SPIKENAV_SHARED")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2].parent / "shared"  # src/spikenav/data.py -> <checkout>/..


def aldrich_dir() -> Path | None:
    """``shared/data/aldrich`` if it holds the learned network, else None."""
    d = shared_dir() / "data" / "aldrich"
    return d if (d / "fixed_wgts.pkl").is_file() else None
