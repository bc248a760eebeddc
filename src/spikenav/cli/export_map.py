"""``spikenav export-map``: a model as a Nav2 map (trinary or scale) or a costmap filter mask."""

from __future__ import annotations

from spikenav._util.outpolicy import Declaration, Output
from spikenav.cli.main import finish_parser, print_json


def register(sub) -> None:
    """Add the `spikenav export-map` parser to `sub`."""
    p = sub.add_parser(
        "export-map",
        help="write a model as a Nav2 map or a costmap filter mask (image + YAML)",
        description="Write the learned or combined cost of entering each cell as a map_server map in "
        "the model's frame: scale mode (default; the cost as occupancy levels) or trinary "
        "(map_saver's 254 free / 0 occupied / 205 unknown); cells without a node are "
        "occupied, unknown cells of the imported map stay unknown. With --mask, write a "
        "keepout or speed filter mask and the costmap_filter_info_server parameters "
        "(OUT_filter_info.yaml).",
    )
    p.add_argument("--model", required=True, help="model file (.npz)")
    p.add_argument("-o", "--out", required=True, help="map YAML to write (the image is written beside it)")
    p.add_argument(
        "--layers",
        default=None,
        help="comma-separated layers (one: its costs; several: their combination; default as plan)",
    )
    p.add_argument("--mode", default="scale", choices=("scale", "trinary"), help="map_server mode (default scale)")
    p.add_argument(
        "--mask", default=None, choices=("keepout", "speed"), help="write a Nav2 costmap filter mask instead of a map"
    )
    finish_parser(p, run, declared)


def declared(args) -> Declaration:
    """Reads the model; writes the YAML (-o) and the PGM beside it (a side output: only over our own)."""
    from pathlib import Path

    out = Path(args.out)
    pgm = out.with_suffix(".pgm")
    return Declaration(
        [args.model], [Output(out, "-o"), Output(pgm, "-o (its PGM)", named=False, owned=_named_by(out, pgm))]
    )


def _named_by(yaml_path, image):
    """True when the YAML beside the PGM (an earlier export) names it as its image."""
    from spikenav.formats.nav2.map_server import MapError, read_yaml

    def test(path) -> bool:
        try:
            return read_yaml(yaml_path).image.resolve() == image.resolve()
        except (MapError, OSError, ValueError):
            return False

    return test


def run(args) -> int:
    """Run `spikenav export-map`; returns the exit code."""
    from pathlib import Path

    from spikenav.formats.nav2.map_server import MapError
    from spikenav.formats.nav2.mapexport import filter_info_path, image_path, write_map, write_mask
    from spikenav.formats.nav2.outputs import check_outputs
    from spikenav.model import load

    out = Path(args.out)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise MapError(f"the output is a map YAML (.yaml), got {out.name}")
    maybe = [out, out.with_suffix(".pgm"), out.with_suffix(".png")] + ([filter_info_path(out)] if args.mask else [])
    check_outputs(maybe, [args.model])
    model = load(args.model)
    src = model.meta.get("map") if isinstance(model.meta, dict) else None
    sources = [src.get(k) for k in ("yaml", "image")] if isinstance(src, dict) else []
    sources += [
        m.get(k) for m in (src or {}).get("masks", {}).values() if isinstance(m, dict) for k in ("yaml", "image")
    ]
    outs = [out, out.with_suffix(".pgm") if args.mask else image_path(out, model, args.mode)]
    outs += [filter_info_path(out)] if args.mask else []
    # the map the model was imported from is never overwritten (the image is written beside the YAML)
    out = check_outputs(outs, [args.model] + [p for p in sources if isinstance(p, str)])[0]
    if args.mask:
        info = write_mask(model, out, args.mask, args.layers)
    else:
        info = write_map(model, out, args.layers, args.mode)
    if args.json:
        print_json(info)
    else:
        what = (
            f"{args.mask} mask (filter type {info['filter_type']}, {info['marked']} cells marked)"
            if args.mask
            else f"{info['mode']} map"
        )
        print(
            f"{info['yaml']} + {Path(info['image']).name}: {what}, {info['width']}x{info['height']}, "
            f"layers {', '.join(info['layers'])}"
            + ("" if info["per_cell_exact"] else " (cells whose in-edges differ: their mean cost)")
        )
    return 0
