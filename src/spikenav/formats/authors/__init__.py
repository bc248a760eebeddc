"""The authors' released data, read safely: network pickles (never through ``pickle``), route logs, and where the data is (``spikenav data fetch``)."""
