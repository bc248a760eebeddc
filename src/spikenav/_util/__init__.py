"""Small utilities every layer may use (progress display); nothing here imports the rest of spikenav."""

__all__: list[str] = []
