"""The progress bar of long-running commands: :mod:`spikenav._util.progress` (library code shows
it too, so it lives below the CLI; this name stays for the commands and for existing imports).
"""

from spikenav._util.progress import progress_bar

__all__ = ["progress_bar"]
