"""Deprecated: moved to :mod:`spikenav.worlds.mujoco.render` (see docs/architecture.md, "Layout")."""

_MOVED_TO = "spikenav.worlds.mujoco.render"

if __name__ == "__main__":  # python -m spikenav.world.mujoco.render keeps working
    import runpy

    runpy.run_module(_MOVED_TO, run_name="__main__", alter_sys=True)
else:
    import importlib as _importlib
    import warnings as _warnings

    _target = _importlib.import_module(_MOVED_TO)
    _warnings.warn(f"{__name__} is deprecated; import {_MOVED_TO} instead", DeprecationWarning, stacklevel=2)
    __all__ = list(getattr(_target, "__all__", [n for n in dir(_target) if not n.startswith("_")]))

    def __getattr__(name: str):
        try:
            return getattr(_target, name)
        except AttributeError:
            pass
        try:
            return _importlib.import_module(f"{_MOVED_TO}.{name}")
        except ModuleNotFoundError:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None

    def __dir__():
        return sorted(set(dir(_target)) | set(globals()))
