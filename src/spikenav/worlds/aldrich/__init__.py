"""The Aldrich Park twin: the park rebuilt from the authors' learned network.

:func:`load_twin` fits the twin (:mod:`.build`, with :mod:`.fit`) to the authors'
``fixed_wgts.pkl`` and returns a :class:`TwinSpec` (:mod:`.twin`), plain data any world can
consume; :class:`AldrichWorld` (:mod:`.world`) drives the park's robot in it, and
:func:`make_aldrich` builds that world (``make_world("aldrich")``). Without the authors' data
:class:`TwinDataError` says how to fetch it.
"""

from spikenav.worlds.aldrich.build import load_twin, make_aldrich
from spikenav.worlds.aldrich.twin import TwinDataError, TwinSpec
from spikenav.worlds.aldrich.world import AldrichWorld

__all__ = ["AldrichWorld", "TwinDataError", "TwinSpec", "load_twin", "make_aldrich"]
