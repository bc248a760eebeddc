"""Optional peers. Each may be missing; the suite then runs our side and says which it skipped.

``SPIKENAV_BENCH_DISABLE=pyastar2d,skimage`` (or :data:`DISABLED`) pretends a peer is not
installed (used by the tests).
"""

from __future__ import annotations

import importlib
import os

OPTIONAL = {
    "pyastar2d": "pyastar2d",
    "skimage": "scikit-image",
    "igraph": "igraph",
    "networkx": "networkx",
    "tcod": "tcod",
}
DISABLED: set[str] = set()


def load(name: str):
    """The peer module, or None when it is not installed (or disabled)."""
    off = DISABLED | {s.strip() for s in os.environ.get("SPIKENAV_BENCH_DISABLE", "").split(",") if s.strip()}
    if name in off:
        return None
    try:
        if name == "skimage":
            return importlib.import_module("skimage.graph")
        if name == "tcod":
            return importlib.import_module("tcod.path")
        return importlib.import_module(name)
    except Exception:  # ImportError, or a broken install
        return None


def versions() -> dict[str, str | None]:
    """Return the installed version of every optional peer distribution, None where it is not importable."""
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {}
    for mod, dist in OPTIONAL.items():
        if load(mod) is None:
            out[dist] = None
            continue
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = "unknown"
    return out


# --------------------------------------------------------------------------- problem mappings
def astar_path(pyastar2d, weights, start, goal):
    """pyastar2d on float32 cell costs, 8-connected: a move costs the weight of the cell entered
    (diagonals are not scaled by sqrt(2) in pyastar2d 1.x; checked by the tests).
    """
    return pyastar2d.astar_path(weights, start, goal, allow_diagonal=True)


def mcp_solver(skgraph, cost):
    """scikit-image ``MCP`` (not ``MCP_Geometric``), fully connected: a move costs the cell
    entered, and the start cell's cost is counted once too, so MCP's cumulative cost is ours
    plus ``cost[start]``.
    """
    return skgraph.MCP(cost, fully_connected=True)


def mcp_query(mcp, start, goal):
    """Run a scikit-image MCP query; return the cumulative cost at ``goal`` and the traced path of cells."""
    costs, _ = mcp.find_costs([start], [goal], find_all_ends=True)
    return costs[goal], mcp.traceback(goal)


# --------------------------------------------------------------------------- point-to-point peers
def igraph_graph(igraph, edge_src, edge_dst, n: int, weights):
    """A directed igraph Graph of the same edges, weights as the ``weight`` edge attribute."""
    g = igraph.Graph(n=int(n), edges=list(zip(map(int, edge_src), map(int, edge_dst))), directed=True)
    g.es["weight"] = [float(w) for w in weights]
    return g


def igraph_path(g, s: int, t: int) -> list[int]:
    """Igraph's ``get_shortest_path`` with weights: Dijkstra in C that stops once ``t`` is settled."""
    return g.get_shortest_path(s, t, weights="weight", output="vpath")


def networkx_graph(nx, edge_src, edge_dst, weights):
    """Build a networkx ``DiGraph`` with one weighted edge per ``(edge_src, edge_dst, weight)``."""
    g = nx.DiGraph()
    g.add_weighted_edges_from(zip(map(int, edge_src), map(int, edge_dst), map(float, weights)))
    return g
