"""``spikenav demo``: the main job (``make demo``)."""

from __future__ import annotations

from pathlib import Path

from ..cli import print_json

SHARED_FIXED = Path(__file__).resolve().parents[3].parent / "shared" / "data" / "aldrich" / "fixed_wgts.pkl"


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the main job", description="Plan routes on the authors' learned map (or a generated one).")
    p.add_argument("--out", default="out/demo", help="output directory")
    p.add_argument("--quick", action="store_true", help="a handful of trials (for tests)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def _model():
    import numpy as np

    from .. import Model, import_legacy

    if SHARED_FIXED.exists():
        return import_legacy(SHARED_FIXED), f"the authors' learned map ({SHARED_FIXED.name})"
    m = Model.grid(17, 17, 5.0, origin=(33.646362, -117.843127), rotation_deg=20)
    rng = np.random.default_rng(0)
    m.layers.values[:] = rng.uniform(1, 10, m.layers.values.shape)
    return m, "a generated 17x17 map with random costs (../shared not present)"


def run(args) -> int:
    model, what = _model()
    routes = [((0, 0), (11, 3)), ((12, 11), (5, 11)), ((2, 14), (7, 15)), ((16, 0), (0, 16))]
    rows = []
    for s, g in routes:
        try:
            r = model.plan(s, g)
        except Exception as exc:  # a cell missing from the map: report, go on
            rows.append({"start": s, "goal": g, "error": str(exc)})
            continue
        rows.append({"start": s, "goal": g, **r.to_dict()})
    if args.json:
        print_json({"map": what, "routes": rows})
        return 0
    print(f"SWP routes on {what}:")
    for row in rows:
        if "error" in row:
            print(f"  {row['start']} -> {row['goal']}: {row['error']}")
        else:
            print(f"  {row['start']} -> {row['goal']}: {len(row['path']) - 1} steps, {row['length_m']:.1f} m, "
                  f"normalized cost {row['normalized_cost']:.2f}, {row['spikes']} spikes")
    return 0
