"""``spikenav/Park-v0``, a Gymnasium environment over any world (:mod:`.env`), registered by ``import spikenav`` without importing Gymnasium (:mod:`.registration`)."""
