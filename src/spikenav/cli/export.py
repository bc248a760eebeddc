"""``spikenav export``: the earlier name of ``spikenav export-nir`` (one implementation, :mod:`.export_nir`)."""

from __future__ import annotations

from spikenav.cli.export_nir import add_parser


def register(sub) -> None:
    """Add `spikenav export`, the earlier name of `spikenav export-nir`, to `sub`."""
    add_parser(sub, "export", "alias of export-nir: export a model's SWP network to NIR")
