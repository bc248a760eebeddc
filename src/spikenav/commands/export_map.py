"""``spikenav export-map``: a model's per-cell cost as a Nav2 map (scale-mode PGM + YAML)."""

from __future__ import annotations

from ..cli import print_json
from ..io.outpolicy import Declaration, Output, declare


def register(sub) -> None:
    p = sub.add_parser("export-map", help="write a model's cost as a Nav2 map (scale-mode PGM + YAML)",
                       description="Write the learned or combined cost of entering each cell as a map_server map "
                                   "(scale mode) in the model's frame; cells without a node are occupied.")
    p.add_argument("--model", required=True, help="model file (.npz)")
    p.add_argument("-o", "--out", required=True, help="map YAML to write (the PGM is written beside it)")
    p.add_argument("--layers", default=None,
                   help="comma-separated layers (one: its costs; several: their combination; default as plan)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
    declare(p, declared)


def declared(args) -> Declaration:
    """Reads the model; writes the YAML (-o) and the PGM beside it (a side output: only over our own)."""
    from pathlib import Path

    out = Path(args.out)
    pgm = out.with_suffix(".pgm")
    return Declaration([args.model], [Output(out, "-o"),
                                      Output(pgm, "-o (its PGM)", named=False, owned=_named_by(out, pgm))])


def _named_by(yaml_path, image):
    """True when the YAML beside the PGM (an earlier export) names it as its image."""
    from ..maps.nav2 import MapError, read_yaml

    def test(path) -> bool:
        try:
            return read_yaml(yaml_path).image.resolve() == image.resolve()
        except (MapError, OSError, ValueError):
            return False

    return test


def run(args) -> int:
    from pathlib import Path

    from ..maps.gridmodel import write_map
    from ..maps.nav2 import MapError
    from ..maps.outputs import check_outputs
    from ..model import load

    out = Path(args.out)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise MapError(f"the output is a map YAML (.yaml), got {out.name}")
    check_outputs([out, out.with_suffix(".pgm")], [args.model])
    model = load(args.model)
    src = model.meta.get("map") if isinstance(model.meta, dict) else None
    sources = [src.get(k) for k in ("yaml", "image")] if isinstance(src, dict) else []
    sources += [m.get(k) for m in (src or {}).get("masks", {}).values() if isinstance(m, dict) for k in ("yaml", "image")]
    # the map the model was imported from is never overwritten (the PGM is written beside the YAML)
    out, _ = check_outputs([out, out.with_suffix(".pgm")], [args.model] + [p for p in sources if isinstance(p, str)])
    info = write_map(model, out, args.layers)
    if args.json:
        print_json(info)
    else:
        print(f"{info['yaml']} + {Path(info['image']).name}: {info['width']}x{info['height']}, "
              f"resolution {info['resolution']} m, layers {', '.join(info['layers'])}"
              + ("" if info["per_cell_exact"] else " (cells whose in-edges differ: their mean cost)"))
    return 0
