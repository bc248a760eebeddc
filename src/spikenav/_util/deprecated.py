"""Public names that moved up a layer: the old module forwards them by name, with a warning.

Unlike a moved module (:mod:`spikenav._util.moved`, a shim module), the old module stays and
keeps its other names; only the moved ones forward.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from typing import Any

__all__ = ["moved_names"]


def moved_names(module: str, moved: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` (PEP 562) for names that moved to another module.

    ``module.NAME`` for a ``NAME`` in ``moved`` warns (``DeprecationWarning``, naming the new
    place) and returns ``NAME`` of the module ``moved[NAME]``, resolved by name when it is
    asked for. It is how a public name keeps working after it moved up a layer: the old module
    holds no import of the new one, and nothing inside spikenav uses the old name.

    Parameters
    ----------
    module : str
        The ``__name__`` of the module the names were in.
    moved : dict
        ``name -> dotted name of the module that holds it now``.

    Returns
    -------
    callable
        To assign to the old module's ``__getattr__``.

    Examples
    --------
    >>> import warnings
    >>> from spikenav._util.deprecated import moved_names
    >>> from spikenav._util.text import one_line
    >>> getter = moved_names("old.place", {"one_line": "spikenav._util.text"})
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     getter("one_line") is one_line
    True
    >>> str(caught[0].message)
    'old.place.one_line is deprecated; use spikenav._util.text.one_line instead'
    """

    def __getattr__(name: str) -> Any:
        new = moved.get(name)
        if new is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        warnings.warn(f"{module}.{name} is deprecated; use {new}.{name} instead", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(new), name)

    return __getattr__
