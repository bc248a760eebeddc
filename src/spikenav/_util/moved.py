"""Old import paths that keep working after a move: a shim module forwards to the new module.

A shim is four lines: its docstring, this import, ``_MOVED_TO = "new.module"`` and
``forward(globals(), _MOVED_TO)``.
"""

from __future__ import annotations

import importlib
import runpy
import warnings

__all__ = ["forward"]


def forward(namespace: dict, new: str) -> None:
    """Make the module whose globals are ``namespace`` stand for the module ``new``.

    Run as a script (``python -m old.path``), it runs ``new`` as ``__main__``. Imported, it warns
    (``DeprecationWarning``, naming ``new``) and resolves every attribute and submodule on ``new``.

    Parameters
    ----------
    namespace : dict
        The shim module's ``globals()``.
    new : str
        The dotted name of the module it moved to.
    """
    name = namespace["__name__"]
    if name == "__main__":
        runpy.run_module(new, run_name="__main__", alter_sys=True)
        return
    target = importlib.import_module(new)
    warnings.warn(f"{name} is deprecated; import {new} instead", DeprecationWarning, stacklevel=3)
    namespace["__all__"] = list(getattr(target, "__all__", [n for n in dir(target) if not n.startswith("_")]))

    def __getattr__(attr: str):
        try:
            return getattr(target, attr)
        except AttributeError:
            pass
        try:
            return importlib.import_module(f"{new}.{attr}")
        except ModuleNotFoundError:
            raise AttributeError(f"module {name!r} has no attribute {attr!r}") from None

    def __dir__():
        return sorted(set(dir(target)) | set(namespace))

    namespace["__getattr__"] = __getattr__
    namespace["__dir__"] = __dir__
