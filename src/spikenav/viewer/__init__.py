"""``spikenav view``: one self-contained HTML page to click routes on a learned map.

The page holds the model's graph and cost layers (base64 little-endian arrays in a JSON
block, exact to the bit) and two small dependency-free scripts: ``planner.js`` (the SWP:
the same layer combination, rounding, event-queue order, causal tie rule and legacy
trace-back as :mod:`spikenav.swp.event.engine` / :mod:`spikenav.swp.readout`, and numpy's pairwise
summation for path sums, so a route clicked in the page equals ``spikenav plan``'s) and
``ui.js`` (the map, clicks, layer toggles, the wave animation, the trial slider).

Functions
---------
export_data  the page's data from a model file or a training run directory
build_page   the HTML text
write_page   build and write atomically
serve        serve one page on 127.0.0.1 until interrupted
"""

from __future__ import annotations

import base64
import html
import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from spikenav._util.atomic import write_text_atomic
from spikenav.core.errors import SpikenavError

__all__ = ["ViewError", "build_page", "export_data", "serve", "write_page"]

#: The page's generator tag: ``spikenav view`` replaces a default-named page only when it holds this.
GENERATOR = '<meta name="generator" content="spikenav view">'
#: Checkpoints put on the trial slider of a training run (evenly spaced, the last included).
MAX_CHECKPOINTS = 24


class ViewError(SpikenavError, ValueError):
    """The path is neither a model file nor a training run."""


def _b64(a: np.ndarray, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()).decode("ascii")


def _layer_set(layers, names) -> dict:
    return {n: _b64(layers[n], "f8") for n in names}


def _graph_data(graph) -> dict:
    from spikenav.report.mapplot import removed_positions

    xy = np.asarray(graph.xy, float)
    return {
        "n": int(graph.n_nodes),
        "m": int(graph.n_edges),
        "shape": list(map(int, graph.shape)),
        "indptr": _b64(graph.indptr, "i4"),
        "indices": _b64(graph.indices, "i4"),
        "elen": _b64(graph.edge_length_m, "f8"),
        "rowcol": _b64(graph.rowcol.ravel(), "i4"),
        "xy": _b64(xy.ravel(), "f8"),
        "removed": _b64(removed_positions(graph).ravel(), "f8"),
        "geodetic": graph.latlon is not None,
    }


def export_data(path: str | Path, max_checkpoints: int = MAX_CHECKPOINTS) -> dict:
    """The viewer's data from a model file (``.npz``) or a training run directory.

    A run adds its world's true layers (``truth.npz``) and evenly spaced checkpoints for the
    trial slider (trial 0 = the untrained map, every layer 1).

    Parameters
    ----------
    path : path
        A model file or a training run directory.
    max_checkpoints : int
        At most this many checkpoints of a run on the trial slider.

    Returns
    -------
    dict
        JSON-ready: ``format, title, source, kind ("model" or "run"), imported, graph, layers,
        default_layers, learned (one layer set per trial shown), truth``; arrays as base64.

    Raises
    ------
    ViewError
        If ``path`` is neither.
    ModelFileError
        If a model file is unreadable.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from spikenav import CostLayers, Model, WaypointGraph
    >>> from spikenav.viewer import export_data
    >>> g = WaypointGraph.grid(3, 3, 5.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     data = export_data(Model(g, CostLayers(g.n_edges, ["current", "slope"])).save(Path(tmp) / "m.npz"))
    >>> data["kind"], data["graph"]["n"], data["layers"]
    ('model', 9, ['current', 'slope'])
    """
    from spikenav.core.layers import DEFAULT_QUERY
    from spikenav.model import load

    path = Path(path)
    if path.is_dir():
        if not (path / "model.npz").is_file():
            raise ViewError(f"{path} is not a training run (no model.npz); give a run directory or a model file")
        model = load(path / "model.npz")
        kind = "run"
    elif path.is_file():
        model = load(path)
        kind = "model"
    else:
        raise ViewError(f"{path} does not exist; give a training run directory or a model file")
    from spikenav.report.mapimage import imported_kind

    names = list(model.layers.names)
    data: dict[str, Any] = {
        "format": "spikenav-viewer/1",
        "title": f"spikenav view: {path.name}",
        "source": str(path),
        "kind": kind,
        "imported": imported_kind(model),  # a Nav2 map or route graph: every cost is the map's, none "never driven"
        "graph": _graph_data(model.graph),
        "layers": names,
        "default_layers": [n for n in DEFAULT_QUERY if n in names] or names,
        "learned": [
            {
                "trial": int(model.meta.get("trials", 0) or 0),
                "label": "final",
                "values": _layer_set(model.layers, names),
            }
        ],
        "truth": None,
    }
    if kind == "run":
        _add_run(data, path, model, names, max_checkpoints)
    return data


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


_CSS = """
*{box-sizing:border-box}body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0;color:#222;background:#fafafa}
header{padding:.6em 1em;background:#24323f;color:#fff}header h1{font-size:1.15em;margin:0}header p{margin:.2em 0 0;font-size:.85em;color:#cfd8e0}
main{display:flex;flex-wrap:wrap;gap:1em;padding:1em;max-width:1400px;margin:0 auto}
#mapbox{flex:1 1 600px;min-width:0;background:#fff;border:1px solid #ddd;border-radius:4px}
#map{width:100%;height:auto;max-height:85vh;display:block;touch-action:manipulation}
aside{flex:0 1 340px;min-width:0;font-size:.92em}aside section{background:#fff;border:1px solid #ddd;border-radius:4px;padding:.6em .8em;margin-bottom:.8em}
aside h2{font-size:1em;margin:.1em 0 .4em}label{display:inline-block;margin:.15em .8em .15em 0}
#result{white-space:pre-wrap;word-break:break-word;font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.85em}
#message{font-weight:600}#message.error{color:#b00020}button{font:inherit;padding:.25em .8em}
input[type=range]{width:100%}.hint{color:#555;font-size:.85em}code{font-size:.85em;word-break:break-all}
@media (max-width:700px){main{padding:.5em;gap:.5em}aside{flex:1 1 100%}}
"""


def _grey_hint(data: dict) -> str:
    if data.get("imported"):
        return f"every cost comes from the imported {html.escape(str(data['imported']))}."
    return "grey: never driven (still the initial cost)."


def _add_run(data: dict[str, Any], path: Path, model: Any, names: list[str], max_checkpoints: int) -> None:
    """A run's true layers and evenly spaced checkpoints (the trial slider), into ``data``."""
    from spikenav.model import load
    from spikenav.runs.folder import load_truth

    if (path / "truth.npz").is_file():
        truth = load_truth(path)
        if all(n in truth for n in names):
            data["truth"] = {n: _b64(np.asarray(truth[n], float), "f8") for n in names}
    cks = sorted(
        (int(p.stem.split("_")[1]), p)
        for p in (path / "checkpoints").glob("trial_*.npz")
        if p.stem.split("_")[1].isdigit()
    )
    if cks:
        keep = np.unique(np.linspace(0, len(cks) - 1, min(max_checkpoints, len(cks))).round().astype(int))
        steps: list[dict[str, Any]] = [{"trial": 0, "label": "untrained", "values": None}]
        for k in keep:
            trial, p = cks[int(k)]
            m = load(p)
            if m.graph.n_edges != model.graph.n_edges or list(m.layers.names) != names:
                continue
            steps.append({"trial": trial, "label": f"after trial {trial}", "values": _layer_set(m.layers, names)})
        last = steps[-1]
        data["learned"] = steps if last["trial"] == data["learned"][0]["trial"] else steps + data["learned"]


def build_page(data: dict) -> str:
    """The page's HTML (no external resources; works from ``file://``).

    Parameters
    ----------
    data : dict
        From :func:`export_data`.

    Returns
    -------
    str
        The whole page: the data block (every ``<``, ``>`` and ``&`` escaped) and the scripts.

    Examples
    --------
    >>> from tempfile import TemporaryDirectory
    >>> from spikenav.model import Model
    >>> from spikenav.viewer import build_page, export_data
    >>> with TemporaryDirectory() as tmp:
    ...     page = build_page(export_data(Model.grid(3, 3).save(f"{tmp}/park.npz")))
    >>> page.startswith("<!DOCTYPE html>") and "9 waypoints, 40 edges" in page
    True
    """
    # every "<" (and ">", "&") escaped: neither "</script>" nor "<!--" can end or bend the data block
    payload = (
        json.dumps(data, separators=(",", ":")).replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    )
    title = html.escape(data["title"])
    src = html.escape(data["source"])
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">{GENERATOR}<meta name="viewport" content="width=device-width,initial-scale=1"><link rel="icon" href="data:,">
<title>{title}</title><style>{_CSS}</style></head><body>
<header><h1>{title}</h1><p>{src} &middot; {data["graph"]["n"]} waypoints, {data["graph"]["m"]} edges &middot;
click a start, then a goal: the Spiking Wavefront Planner runs in this page</p></header>
<main>
<div id="mapbox"><svg id="map" xmlns="http://www.w3.org/2000/svg" role="img" aria-label="waypoint map"></svg></div>
<aside>
<section><h2>Route</h2><div id="message">Click a start waypoint.</div><div id="result"></div>
<p><button id="replay" type="button" disabled>Replay wave</button> <button id="clear" type="button">Clear</button></p>
<p class="hint">Equivalent command: <code id="command"></code></p></section>
<section><h2>Cost layers</h2><div id="layers"></div>
<div id="mapkind"><label><input type="radio" name="kind" value="learned" checked> learned</label>
<label><input type="radio" name="kind" value="true" id="kind-true"> true (world)</label></div>
<label>readout <select id="readout"><option value="causal">causal</option><option value="legacy">legacy</option></select></label>
<label>delay resolution <input id="resolution" type="number" min="1" max="100" value="1" style="width:4em"></label></section>
<section id="trials"><h2>Training</h2><input id="trial" type="range" min="0" max="0" value="0" step="1" aria-label="trial">
<div id="trial-label"></div></section>
<section><h2>Legend</h2><svg id="legend" width="310" height="110" viewBox="0 0 310 110" xmlns="http://www.w3.org/2000/svg"></svg>
<p class="hint">Each half of a segment shows the cost of driving into the waypoint at its end; {_grey_hint(data)}
White circle: start, gold star: goal, nodes during the wave: first-spike time.</p></section>
</aside></main>
<script id="spikenav-data" type="application/json">{payload}</script>
<script>{_asset("planner.js")}</script>
<script>{_asset("ui.js")}</script>
</body></html>
"""


def write_page(source: str | Path, out: str | Path, max_checkpoints: int = MAX_CHECKPOINTS) -> Path:
    """Export ``source`` (model file or run) and write the page atomically.

    Parameters
    ----------
    source : path
        A model file or a training run directory (:func:`export_data`).
    out : path
        The HTML file to write.
    max_checkpoints : int
        At most this many checkpoints of a run on the trial slider.

    Returns
    -------
    Path
        ``out``.

    Examples
    --------
    >>> import tempfile
    >>> from spikenav.model import Model
    >>> from spikenav.viewer import write_page
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_page(Model.grid(2, 4, layers=["cost"]).save(f"{tmp}/m.npz"), f"{tmp}/view.html").name
    'view.html'
    """
    out = Path(out)
    write_text_atomic(out, build_page(export_data(source, max_checkpoints)))
    return out


def serve(page: str | Path, port: int = 0, on_ready=None) -> None:
    """Serve ``page`` (and only it) on ``http://127.0.0.1:PORT/`` until interrupted.

    Parameters
    ----------
    page : path
        An HTML file (:func:`write_page`).
    port : int
        The port (0: a free one).
    on_ready : callable, optional
        Called with the URL once the socket listens.

    Examples
    --------
    It blocks until interrupted (Ctrl-C), so it is not run here:

    >>> from spikenav.viewer import serve
    >>> serve("view.html", on_ready=print)  # doctest: +SKIP
    http://127.0.0.1:...
    """
    import http.server

    body = Path(page).read_bytes()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            if self.path.split("?")[0] not in ("/", "/index.html"):
                self.send_error(404)
                return
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):
            pass

    class Server(http.server.ThreadingHTTPServer):
        daemon_threads = True

        def handle_error(self, request, client_address):
            # a client that resets or leaves early is its own business: no traceback on our stderr
            import sys

            exc = sys.exc_info()[1]
            if not isinstance(exc, (ConnectionError, TimeoutError)):
                print(f"spikenav view: error serving {client_address[0]}: {type(exc).__name__}: {exc}", file=sys.stderr)

    with Server(("127.0.0.1", int(port)), Handler) as httpd:
        if on_ready is not None:
            on_ready(f"http://127.0.0.1:{httpd.server_address[1]}/")
        try:
            httpd.serve_forever()
        except KeyboardInterrupt:
            pass
