"""The authors' released data, read safely: network pickles (never through ``pickle``), route logs, and where the data is (``spikenav data fetch``).

* :func:`legacy_parts` / :func:`read_legacy_network`: a network pickle as a model's parts or as
  plain arrays (:mod:`spikenav.formats.authors.legacy`);
* :func:`safe_load_pickle`: the plain-data pickle interpreter they use
  (:mod:`spikenav.formats.authors.plainpickle`);
* :mod:`spikenav.formats.authors.routes` (route logs) and :mod:`spikenav.formats.authors.data`
  (where the released files are).
"""

from spikenav.formats.authors.legacy import LEGACY_LAYERS, LEGACY_QUERY, legacy_parts, read_legacy_network
from spikenav.formats.authors.plainpickle import safe_load_pickle

__all__ = ["LEGACY_LAYERS", "LEGACY_QUERY", "legacy_parts", "read_legacy_network", "safe_load_pickle"]
