"""Learning from a driven trial: readings -> per-leg costs -> a delay update, and the fill-in.

One step for every caller (the simulated agent, bag learning, the adaptation experiment, the
ROS nodes): :func:`learn_trial` from readings, :func:`learn_drive` from a world's drive. The
update rules are named choices (:data:`RULES`, applied by :func:`apply_rule`; the traces of
Eq. 6 by :func:`eligibility`); the fill-in of never-learned delays is its own step
(:func:`fill_unlearned`); goals are drawn by :func:`explore_goal`.

Modules: ``step`` (the step), ``rules`` (the update rules), ``eprop`` (Eqs. 5 and 6),
``costs`` (readings -> costs), ``fillin`` (the fill-in), ``explore`` (Levy-flight goals),
``schedule`` (the training schedule recovered from the authors' per-trial snapshots). A
training run in a folder (:mod:`spikenav.learning.agent`, with ``trainconfig`` and ``trial``)
and learning from bags (:mod:`spikenav.learning.bags`, with ``legtable``) sit a layer higher,
with the run folders and the model file they write, so they are not imported here.
"""

from spikenav.learning.costs import leg_costs
from spikenav.learning.eprop import EpropError, eligibility
from spikenav.learning.explore import EXPLORATIONS, explore_goal
from spikenav.learning.fillin import fill_unlearned
from spikenav.learning.rules import RULES, TRAINING_RULE, apply_rule
from spikenav.learning.step import LearnedTrial, learn_drive, learn_trial, pair_legs

__all__ = [
    "EXPLORATIONS",
    "RULES",
    "TRAINING_RULE",
    "EpropError",
    "LearnedTrial",
    "apply_rule",
    "eligibility",
    "explore_goal",
    "fill_unlearned",
    "leg_costs",
    "learn_drive",
    "learn_trial",
    "pair_legs",
]
