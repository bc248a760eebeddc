"""File formats: our model files, the authors' files, Nav2 maps, bags, Foxglove logs and NIR.

Every reader checks its input and raises a :class:`~spikenav.core.errors.SpikenavError` subclass; every writer is atomic.
"""
