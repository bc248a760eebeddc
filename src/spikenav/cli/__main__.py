"""``python -m spikenav.cli``: the same as the ``spikenav`` command."""

from spikenav.cli.main import main

if __name__ == "__main__":
    raise SystemExit(main())
