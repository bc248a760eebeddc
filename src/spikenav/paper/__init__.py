"""The paper's tables and figures: the evaluation engine, the statistics, and each result from simulation (``*_sim``) next to the same result from the authors' data (``*_authors``).

Every function returns plain dicts of builtins (JSON-ready); figures are drawn by :mod:`spikenav.report.figures`.
"""
