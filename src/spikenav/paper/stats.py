"""Statistics for the planner comparisons: t-tests with Bonferroni correction and 99% CIs.

The paper compares planners with "a t-test with Bonferroni correction". For Table II every
planner is run on the *same* (start, goal) pairs, so the comparison is a **paired** t-test
(:func:`scipy.stats.ttest_rel`) on the per-pair differences. For Table I the planners drove
different numbers of routes, so the comparison there is **Welch's** independent t-test
(:func:`scipy.stats.ttest_ind` with ``equal_var=False``). Both are two-sided. The Bonferroni
correction multiplies each p-value by the number of comparisons made (capped at 1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import ModuleType
from typing import Any

import numpy as np

DEFAULT_LEVEL = 0.99


def _scipy_stats() -> ModuleType:
    """scipy.stats, imported when a test runs: it takes about a second to import, and every
    command line would pay it (the CLI's parsers import the tables' column names from here).
    """
    import scipy.stats

    return scipy.stats


def bonferroni(p: float | np.ndarray, n_comparisons: int):
    """Bonferroni-corrected p-value(s): ``min(1, p * n_comparisons)``."""
    if int(n_comparisons) < 1:
        raise ValueError("n_comparisons must be >= 1")
    out = np.minimum(1.0, np.asarray(p, dtype=np.float64) * int(n_comparisons))
    return float(out) if out.ndim == 0 else out


def ttest_vs(reference, other, n_comparisons: int = 1, paired: bool = True) -> dict:
    """Two-sided t-test of ``other`` against ``reference``, Bonferroni-corrected.

    Parameters
    ----------
    reference, other : array-like
        Per-sample values. With ``paired=True`` they must be aligned (same pairs); samples
        where either is NaN are dropped together. With ``paired=False`` NaNs are dropped from
        each side separately and Welch's test is used.
    n_comparisons : int
        Number of comparisons in the family (the Bonferroni factor).
    paired : bool

    Returns
    -------
    dict with ``t``, ``p`` (uncorrected), ``p_value`` (corrected), ``n`` (samples used; for
    the independent test ``n_reference``/``n_other``), ``paired``, ``n_comparisons``.
    """
    a = np.asarray(reference, dtype=np.float64).reshape(-1)
    b = np.asarray(other, dtype=np.float64).reshape(-1)
    if paired:
        if a.shape != b.shape:
            raise ValueError("a paired t-test needs aligned samples of equal length")
        ok = np.isfinite(a) & np.isfinite(b)
        a, b = a[ok], b[ok]
        if len(a) < 2:
            t, p = math.nan, math.nan
        elif np.all(a == b):
            t, p = 0.0, 1.0  # identical samples: no difference (scipy would return nan)
        else:
            res = _scipy_stats().ttest_rel(b, a)
            t, p = float(res.statistic), float(res.pvalue)
        out: dict[str, Any] = {"n": int(len(a))}
    else:
        a, b = a[np.isfinite(a)], b[np.isfinite(b)]
        if len(a) < 2 or len(b) < 2:
            t, p = math.nan, math.nan
        else:
            res = _scipy_stats().ttest_ind(b, a, equal_var=False)
            t, p = float(res.statistic), float(res.pvalue)
        out = {"n_reference": int(len(a)), "n_other": int(len(b))}
    out.update(
        {
            "t": t,
            "p": p,
            "p_value": bonferroni(p, n_comparisons) if np.isfinite(p) else math.nan,
            "paired": bool(paired),
            "n_comparisons": int(n_comparisons),
        }
    )
    return out


def confidence_interval(x, level: float = DEFAULT_LEVEL) -> tuple[float, float, float]:
    """``(mean, low, high)``: Student-t confidence interval of the mean (NaNs dropped)."""
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return (math.nan, math.nan, math.nan)
    m = float(x.mean())
    if len(x) < 2:
        return (m, math.nan, math.nan)
    half = float(_scipy_stats().t.ppf(0.5 + level / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    return (m, m - half, m + half)


def cost_vs_distance(
    reference_lengths,
    per_pair_costs,
    thresholds: Sequence[float] | None = None,
    level: float = DEFAULT_LEVEL,
    confidence: float | None = None,
    n_points: int = 40,
) -> dict:
    """Mean cost of the pairs whose reference length is at least ``x``, with CI bands.

    This is the paper's "cost vs minimum path length" figure: for each threshold ``x`` keep the
    pairs with ``reference_lengths >= x`` (typically the shortest possible length of each pair)
    and average each planner's per-pair cost over them.

    Parameters
    ----------
    reference_lengths : (m,) array
    per_pair_costs : (m,) array, or mapping planner -> (m,) array
    thresholds : sequence of float, optional
        Default: ``n_points`` quantiles (0 to 95 %) of ``reference_lengths``.
    level : float
        Confidence level of the bands (default 0.99); ``confidence`` is an alias.

    Returns
    -------
    dict with ``thresholds`` and ``n`` (pairs kept per threshold), and per planner (key
    ``"cost"`` when a single array was given) a dict of ``mean``, ``low``, ``high`` lists.
    With a single array the curve is also given flat as ``x``, ``mean``, ``lo``, ``hi``.
    """
    if confidence is not None:
        level = float(confidence)
    ref = np.asarray(reference_lengths, dtype=np.float64).reshape(-1)
    if thresholds is None:
        fin = ref[np.isfinite(ref)]
        thresholds = np.unique(np.quantile(fin, np.linspace(0, 0.95, n_points))) if len(fin) else []
    thr = np.asarray(thresholds, dtype=np.float64).reshape(-1)
    costs: Mapping[str, np.ndarray] = (
        per_pair_costs if isinstance(per_pair_costs, Mapping) else {"cost": per_pair_costs}
    )
    out: dict = {"thresholds": thr.tolist(), "n": [int(np.sum(ref >= x)) for x in thr], "level": level}
    for key, c in costs.items():
        c = np.asarray(c, dtype=np.float64).reshape(-1)
        if c.shape != ref.shape:
            raise ValueError(f"{key}: costs and reference lengths differ in length")
        rows = [confidence_interval(c[ref >= x], level) for x in thr]
        out[key] = {"mean": [r[0] for r in rows], "low": [r[1] for r in rows], "high": [r[2] for r in rows]}
    if not isinstance(per_pair_costs, Mapping):
        out.update(
            {"x": out["thresholds"], "mean": out["cost"]["mean"], "lo": out["cost"]["low"], "hi": out["cost"]["high"]}
        )
    return out
