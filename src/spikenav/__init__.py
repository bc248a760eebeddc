"""spikenav."""
