"""Register ``spikenav/Park-v0`` with Gymnasium at no cost to ``import spikenav``.

If Gymnasium is already imported, the environment is registered at once. Otherwise a finder
on ``sys.meta_path`` waits for ``import gymnasium`` and registers right after it, so
``import spikenav`` never imports Gymnasium (nor MuJoCo) itself, and works without either.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys

ENV_ID = "spikenav/Park-v0"


def register() -> None:
    """Register the environment with Gymnasium (idempotent).

    ``import spikenav`` already arranges this (:func:`install`); call it after replacing
    Gymnasium's registry.

    Examples
    --------
    >>> import gymnasium
    >>> from spikenav.gym import ENV_ID, register
    >>> register()
    >>> ENV_ID in gymnasium.registry
    True
    """
    from gymnasium.envs.registration import register as _register
    from gymnasium.envs.registration import registry

    if ENV_ID not in registry:
        _register(id=ENV_ID, entry_point="spikenav.gym.env:ParkEnv", disable_env_checker=False)


class _Loader(importlib.abc.Loader):
    def __init__(self, inner):
        self.inner = inner

    def create_module(self, spec):
        return self.inner.create_module(spec)

    def exec_module(self, module):
        self.inner.exec_module(module)
        try:
            register()
        except Exception:  # a broken Gymnasium is Gymnasium's error, not at our import
            pass


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None:
            return None
        spec.loader = _Loader(spec.loader)
        return spec


def install() -> None:
    """Register now if Gymnasium is loaded, else when it is."""
    if "gymnasium" in sys.modules:
        try:
            register()
        except Exception:
            pass
        return
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
