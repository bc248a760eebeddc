"""The nouns every layer shares: the waypoint graph, the cost layers, the errors and the input limits.

Nothing here imports another spikenav package except :mod:`spikenav._util`.
"""
