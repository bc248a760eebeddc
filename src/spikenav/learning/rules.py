"""The E-prop update rules, as named choices (docs/modelling.md "E-prop: the three readings").

The paper: "E-Prop is applied to the delay D_ij between neuron i and j along the traversed
path". Three readings of it exist, each with a name here:

* ``"driven"`` - the rule of the 350 training trials (the authors' ``eProp`` at commits
  c3d560a to c6d2a2c), which produced the paper's Table II network: per driven leg
  ``a -> b`` only the delay of that edge moves, with the trace of the waypoint driven from::

      D_ab <- D_ab + delta * e_a * (m - D_ab)

  a layer without a reading on the leg (cost -1 there; NaN here) is skipped. The blocked layer
  is learned only on a timeout: the timed-out leg ``a -> b`` gets blocked cost 10 (and the
  partial leg's readings), at the same rate ``delta * e_a``. A completed leg leaves it alone.
* ``"incoming"`` - the later rule (commit 016a44c, the HEAD code; the adaptive trials of
  Fig. 5): every delay ``j -> b`` into the entered waypoint moves with its own source neuron's
  trace ``e_j`` (:func:`spikenav.learning.eprop.update` with ``trace="released"``).
* ``"text"`` - the paper's text read as a waypoint rule: every delay into the entered waypoint
  moves by the same amount, with the entered neuron's trace (``trace="text"``).

Updates apply leg by leg in driving order; results stay within [1, 10].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import COST_MAX, COST_MIN, CostLayers
from spikenav.learning import eprop

#: Rule name -> what it is.
RULES = {
    "driven": "training-time rule (c3d560a..c6d2a2c): only the driven edges, each with its source waypoint's trace",
    "incoming": "later rule (016a44c): every delay into the entered waypoint, each with its source neuron's trace",
    "text": "the paper's text as a waypoint rule: every delay into the entered waypoint by the same amount",
}
#: The rule the paper's results were produced with.
TRAINING_RULE = "driven"
#: ``eprop.update`` traces of the waypoint rules.
_TRACE = {"incoming": "released", "text": "text"}


def check_rule(rule: str) -> str:
    """``rule`` if it is one of :data:`RULES`; else :class:`~spikenav.learning.eprop.EpropError`."""
    if rule not in RULES:
        raise eprop.EpropError(f"unknown E-prop rule {rule!r}; choose one of {', '.join(RULES)}")
    return rule


def apply_rule(
    rule: str,
    layers: CostLayers,
    graph: WaypointGraph,
    chain: Sequence[int],
    costs: Mapping[str, npt.ArrayLike],
    elig: npt.ArrayLike,
    delta: float = eprop.DELTA,
    timeout_node: int | None = None,
    timeout_costs: dict[str, float] | None = None,
) -> None:
    """Move the delays of ``layers`` in place for one trial.

    Parameters
    ----------
    rule : one of :data:`RULES`.
    chain : node ids driven, the start first, then every waypoint reached in order.
    costs : layer name -> cost per leg (``len(chain) - 1``; NaN: no reading on that leg).
    elig : eligibility per neuron (:func:`spikenav.learning.eprop.eligibility`).
    timeout_node : the waypoint not reached (the leg ``chain[-1] -> timeout_node`` timed out).
    timeout_costs : ``driven`` only: the timed-out leg's costs (``blocked``: 10, and any
        partial-leg readings); default ``{"blocked": 10}``.

    Raises
    ------
    EpropError
        An unknown rule, a non-finite or negative rate, an eligibility not one finite value per neuron.

    Examples
    --------
    >>> from spikenav.learning import apply_rule
    >>> import numpy as np
    >>> from spikenav.core.graph import WaypointGraph
    >>> from spikenav.core.layers import CostLayers
    >>> g = WaypointGraph.grid(1, 3)
    >>> layers = CostLayers(g.n_edges, ["current"])
    >>> apply_rule("driven", layers, g, [0, 1], {"current": np.array([9.0])}, np.array([1.0, 1.0, 0.0]))
    >>> float(layers["current"][g.edge_id(0, 1)])  # halfway (delta 0.5) from 1 to 9
    5.0
    """
    check_rule(rule)
    chain = [int(v) for v in chain]
    if rule != "driven":
        eprop.update(layers, graph, chain[1:], costs, elig, delta=delta, timeout_node=timeout_node, trace=_TRACE[rule])
        return
    elig = np.asarray(elig, dtype=np.float64)
    delta = float(delta)
    if not (math.isfinite(delta) and delta >= 0):
        raise eprop.EpropError(f"learning rate delta must be finite and >= 0, got {delta!r}")
    if elig.shape != (graph.n_nodes,) or not np.all(np.isfinite(elig) & (elig >= 0)):
        raise eprop.EpropError("eligibility must be one finite, non-negative value per neuron")
    legs = [
        (chain[k], chain[k + 1], {name: float(np.asarray(v, float)[k]) for name, v in costs.items()})
        for k in range(len(chain) - 1)
    ]
    if timeout_node is not None:
        legs.append((chain[-1], int(timeout_node), {**(timeout_costs or {}), "blocked": COST_MAX}))
    for a, b, leg in legs:
        edge = graph.edge_id(a, b)
        rate = delta * elig[a]
        for name, m in leg.items():
            if not math.isfinite(m) or name not in layers.names:
                continue
            m = min(max(m, COST_MIN), COST_MAX)
            d = float(layers[name][edge])
            layers.set(name, np.array([edge]), min(max(d + rate * (m - d), COST_MIN), COST_MAX))


def driven_edges_of(
    rule: str, graph: WaypointGraph, chain: Sequence[int], timeout_node: int | None = None
) -> npt.NDArray[np.int64]:
    """The edges ``rule`` may move for this chain (for checks): driven legs, or every edge into an entered waypoint."""
    check_rule(rule)
    chain = [int(v) for v in chain]
    targets = chain[1:] + ([int(timeout_node)] if timeout_node is not None else [])
    if rule == "driven":
        pairs = list(zip(chain[:-1], chain[1:])) + (
            [(chain[-1], int(timeout_node))] if timeout_node is not None else []
        )
        return np.unique(np.array([graph.edge_id(a, b) for a, b in pairs], dtype=np.int64))
    into = [graph.in_edges[graph.in_indptr[t] : graph.in_indptr[t + 1]] for t in targets]
    return np.unique(np.concatenate(into)) if into else np.zeros(0, np.int64)
