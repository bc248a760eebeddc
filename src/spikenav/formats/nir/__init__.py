"""The Spiking Wavefront Planner's network in NIR (the Neuromorphic Intermediate Representation), and back.

* :func:`to_nir` / :func:`export_nir`: a model's SWP network as a NIR graph or file
  (:mod:`spikenav.formats.nir.exporter`, where the mapping is described);
* :func:`from_nir`: a planner rebuilt from the file alone (:mod:`spikenav.formats.nir.importer`);
* :func:`run_nir`: an independent discrete-time interpreter of NIR graphs
  (:mod:`spikenav.formats.nir.interpreter`).

``nir`` is an optional dependency, imported when one of these is called.
"""

from spikenav.formats.nir.exporter import NirExportError, export_nir, to_nir
from spikenav.formats.nir.importer import from_nir
from spikenav.formats.nir.interpreter import run_nir

__all__ = ["NirExportError", "export_nir", "from_nir", "run_nir", "to_nir"]
