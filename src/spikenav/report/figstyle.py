"""The figures' matplotlib set-up, applied once on import: the Agg backend and readable type."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.style

#: Readable type in every figure (the report shows them at about their natural size).
STYLE: dict[str, Any] = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": 8,
    "svg.fonttype": "none",
    "svg.hashsalt": "spikenav",
}
matplotlib.style.use(STYLE)  # (rcParams.update, typed for a dict of any keys)
