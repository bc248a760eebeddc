"""File formats: our model files, the authors' files, Nav2 maps, bags, Foxglove logs and NIR.

Every reader checks its input and raises a :class:`~spikenav.core.errors.SpikenavError` subclass;
every writer is atomic. Readers return a model's parts (:class:`ModelParts`), never a model:
:mod:`spikenav.model` builds the :class:`~spikenav.model.Model` a layer up.

* :mod:`~spikenav.formats.modelfile`: the spikenav model file (NPZ + JSON, no pickle), read
  safely through :mod:`~spikenav.formats.npzread`;
* :mod:`~spikenav.formats.authors`: the authors' released network pickles and route logs;
* :mod:`~spikenav.formats.nav2`: Nav2 occupancy maps and Route Server graphs;
* :mod:`~spikenav.formats.bags`: ROS 1 / ROS 2 bags of a robot's drives;
* :mod:`~spikenav.formats.foxglove`: MCAP logs and the live Foxglove WebSocket;
* :mod:`~spikenav.formats.nir`: the SWP network in NIR, and back.
"""

from spikenav.formats.parts import ModelParts

__all__ = ["ModelParts"]
