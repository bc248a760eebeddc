"""Small utilities every layer may use; nothing here imports the rest of spikenav.

Atomic writes (:mod:`~spikenav._util.atomic`), output paths and the output policy
(:mod:`~spikenav._util.outpath`, :mod:`~spikenav._util.outpolicy`), bounded JSON
(:mod:`~spikenav._util.jsonio`), the SQLite stores' common base (:mod:`~spikenav._util.sqlitestore`),
downloads, the progress bar, one-line error text
(:mod:`~spikenav._util.text`) and the forwarding of moved modules and names
(:mod:`~spikenav._util.moved`, :mod:`~spikenav._util.deprecated`). The package is private
(``_util``): its modules are imported by path, and it exports nothing itself.
"""

__all__: list[str] = []
