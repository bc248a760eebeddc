"""Error text for one-line messages."""

from __future__ import annotations

__all__ = ["one_line"]


def one_line(exc: object, limit: int = 200) -> str:
    r"""``exc``'s text on one line (whitespace runs collapsed), at most ``limit`` characters.

    Parameters
    ----------
    exc : object
        An exception or any object; its ``str`` is used.
    limit : int
        Longest result.

    Returns
    -------
    str

    Examples
    --------
    >>> from spikenav._util.text import one_line
    >>> one_line(ValueError("bad\n   header"))
    'bad header'
    """
    return " ".join(str(exc).split())[:limit]
