"""Compare two ``results.json`` files of ``spikenav demo``, apart from timings and paths.

Used to check that a refactor moves code without changing results (issue 28)::

    python tools/compare_results.py BEFORE/results.json AFTER/results.json

Prints every differing value (by its JSON path) and exits 1 when there is one. Timings (keys
``timings``, ``seconds``, ``seconds_per_seed`` and ``*_s``) and paths (``run``, ``report``,
``path``, ``sources``) are left out: they differ from run to run by design.
"""

from __future__ import annotations

import json
import math
import sys

SKIPPED = {"timings", "seconds", "seconds_per_seed", "run", "report", "path", "sources"}


def differences(before, after, where: str = "") -> list[str]:
    """Every JSON path at which ``before`` and ``after`` differ (NaN equals NaN)."""
    if isinstance(before, dict) and isinstance(after, dict):
        out = []
        for key in sorted(set(before) | set(after)):
            if key in SKIPPED or key.endswith("_s"):
                continue
            if key not in before or key not in after:
                out.append(f"{where}/{key}: only in {'the second' if key in after else 'the first'}")
            else:
                out += differences(before[key], after[key], f"{where}/{key}")
        return out
    if isinstance(before, list) and isinstance(after, list):
        if len(before) != len(after):
            return [f"{where}: {len(before)} items against {len(after)}"]
        return [d for i, (u, v) in enumerate(zip(before, after)) for d in differences(u, v, f"{where}[{i}]")]
    both_nan = isinstance(before, float) and isinstance(after, float) and math.isnan(before) and math.isnan(after)
    return [] if before == after or both_nan else [f"{where}: {before!r} against {after!r}"]


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: compare_results.py BEFORE.json AFTER.json", file=sys.stderr)
        return 2
    with open(argv[0]) as a, open(argv[1]) as b:
        found = differences(json.load(a), json.load(b))
    print("\n".join(found) if found else "identical apart from timings and paths")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
