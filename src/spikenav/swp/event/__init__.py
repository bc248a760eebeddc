"""The event-driven SWP engine: the wave on a CSR network of synapses, event by event.

A neuron at rest fires on its first input, so the engine keeps a bucket queue of arrival times
and never steps through idle time (:mod:`spikenav.swp.event.engine`). :class:`PathQuery` plans
repeatedly on one network; :func:`query`, :func:`full_wave` and :func:`batch_waves` run single
waves; :class:`Workspace` holds the work arrays of repeated queries.
"""

from spikenav.swp.event.engine import PathQuery, Workspace, batch_waves, full_wave, query

__all__ = ["PathQuery", "Workspace", "batch_waves", "full_wave", "query"]
