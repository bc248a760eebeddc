"""Learning from a driven trial: readings -> per-leg costs -> a delay update, and the fill-in.

One step for every caller (the simulated agent, bag learning, the adaptation experiment, the
ROS nodes): :func:`spikenav.learning.step.learn_trial`. The update rules are named choices
(:data:`spikenav.learning.rules.RULES`); the fill-in of never-learned delays is its own step
(:func:`spikenav.learning.fillin.fill_unlearned`).

Modules: ``step`` (the step), ``rules`` (the update rules), ``costs`` (readings -> costs, the
release's bands), ``fillin`` (the fill-in), ``schedule`` (the training schedule recovered from
the authors' per-trial snapshots). Nothing is imported here, so :mod:`spikenav.model` can use
the fill-in without importing the worlds.
"""

