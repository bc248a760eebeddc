"""The paper's tables and figures: the evaluation engine, the statistics, and each result from simulation (``*_sim``) next to the same result from the authors' data (``*_authors``).

Every function returns plain dicts of builtins (JSON-ready); figures are drawn by :mod:`spikenav.report.figures`.
"""

from spikenav.paper.evaluation import evaluate_pairs, reproduce_table2
from spikenav.paper.pairs import all_pairs
from spikenav.paper.table1_authors import reproduce_table1

__all__ = ["all_pairs", "evaluate_pairs", "reproduce_table1", "reproduce_table2"]
