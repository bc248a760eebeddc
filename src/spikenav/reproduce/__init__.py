"""Reproduction of the paper's results from the authors' released robot data.

* :mod:`.table1` - Table I from real route logs (RRT* / A* / SWP driven by the robot);
* :mod:`.table2` - Table II and Fig. 6 (exhaustive simulated pairs; wraps
  :func:`spikenav.experiments.table2.reproduce_table2`);
* :mod:`.learning` - Fig. 4, the learning curve from per-trial network pickles;
* :mod:`.adaptation` - Fig. 5, re-planning after one and two updates with an obstacle;
* :mod:`.paper` - the published numbers.

Every function returns plain dicts of builtins (JSON-ready); figures are drawn by
:mod:`spikenav.report.figures`.
"""
