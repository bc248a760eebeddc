"""``spikenav import-legacy``: convert an authors' network pickle to a model file."""

from __future__ import annotations

from typing import Any

from spikenav.cli.main import finish_parser, print_json, reads_writes_o


def register(sub) -> None:
    """Add the `spikenav import-legacy` parser to `sub`."""
    p = sub.add_parser(
        "import-legacy",
        help="import an authors' network pickle",
        description="Read an authors' network pickle safely (restricted unpickler) and write a model file.",
    )
    p.add_argument("file", help="network pickle, e.g. ../shared/data/aldrich/fixed_wgts.pkl")
    p.add_argument("-o", "--out", required=True, help="model file to write (.npz)")
    finish_parser(p, run, reads_writes_o("file"))


def run(args) -> int:
    """Run `spikenav import-legacy`; returns the exit code."""
    from spikenav._util.outpath import check_output
    from spikenav.formats.loadcheck import save_loadable
    from spikenav.model import import_legacy

    out = check_output(args.out, inputs=[args.file], kind="file", option="-o")
    model = import_legacy(args.file)
    path = save_loadable(model, out)  # only what `load` reads back (spikenav.formats.loadcheck)
    info: dict[str, Any] = {
        "model": str(path),
        "nodes": model.graph.n_nodes,
        "edges": model.graph.n_edges,
        "layers": list(model.layers.names),
        "shape": list(model.graph.shape) if model.graph.shape is not None else None,
    }
    if args.json:
        print_json(info)
    else:
        print(
            f"wrote {path}: {info['nodes']} waypoints, {info['edges']} directed edges, layers {', '.join(info['layers'])}"
        )
    return 0
