"""``spikenav/Park-v0``: the spikenav worlds as a Gymnasium environment.

The environment is :class:`spikenav.gym.env.ParkEnv` (needs ``pip install spikenav[gym]``).
``import spikenav`` registers its id without importing Gymnasium (:mod:`.registration`), so
``gymnasium.make(ENV_ID, world="park")`` works once Gymnasium is imported.
"""

from spikenav.gym.registration import ENV_ID, register

__all__ = ["ENV_ID", "register"]
