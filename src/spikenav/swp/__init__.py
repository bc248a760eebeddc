"""The Spiking Wavefront Planner: reference dynamics, event-driven engine, readouts and backends."""

#: Simulators of the SWP wave (see :mod:`spikenav.swp.backends`); kept here so that callers can
#: list them without importing the numba engine.
BACKENDS = ("engine", "reference", "brian2")
