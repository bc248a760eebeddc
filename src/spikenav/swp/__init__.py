"""The Spiking Wavefront Planner (SWP, Eqs. 1-4 of the paper): its dynamics, engines and readouts.

The package's top holds what every engine is checked against or read through: the reference
dynamics stepped literally (:mod:`spikenav.swp.dynamics`), the readouts
(:mod:`spikenav.swp.readout`), spike and synaptic-event counts (:mod:`spikenav.swp.neurocost`)
and the simulators behind ``--backend`` (:mod:`spikenav.swp.backends`). The engines are
subpackages: :mod:`spikenav.swp.event` (the wave on a CSR network), :mod:`spikenav.swp.grid`
(on raster maps, and the goal-directed wave) and :mod:`spikenav.swp.replan` (incremental
repairs). Importing this package loads none of them (no numba).

Examples
--------
>>> from spikenav.swp import BACKENDS
>>> BACKENDS
('engine', 'reference', 'brian2')
"""

#: Simulators of the SWP wave (see :mod:`spikenav.swp.backends`); kept here so that callers can
#: list them without importing the numba engine.
BACKENDS = ("engine", "reference", "brian2")

__all__ = ["BACKENDS"]
