"""The one place spikenav imports MuJoCo.

MuJoCo is a heavy optional dependency (``pip install 'spikenav[mujoco]'``): no module imports it
at the top; every user calls :func:`import_mujoco` when it builds or drives a world, so importing
``spikenav.worlds.mujoco`` stays cheap and a missing MuJoCo is one error saying how to install it.
The one other ``import mujoco`` is :data:`GL_PROBE`, which runs in a child process.
"""

from __future__ import annotations

from types import ModuleType

from spikenav.worlds.park.config import WorldError

#: Python code a child process runs to learn whether MuJoCo can render offscreen there (a missing
#: GL can abort the process that tries it, so it is not tried in this one): the child's own import.
GL_PROBE = (
    "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1\"/></worldbody></mujoco>');"
    "r = mujoco.Renderer(m, 8, 8); d = mujoco.MjData(m); mujoco.mj_forward(m, d); r.update_scene(d); r.render()"
)


class MujocoMissingError(WorldError):
    """The ``mujoco`` package is not installed."""


def import_mujoco() -> ModuleType:
    """``import mujoco``, or a one-line error saying how to install it.

    Returns
    -------
    module
        The ``mujoco`` package.

    Raises
    ------
    MujocoMissingError
        MuJoCo is not installed.
    """
    try:
        import mujoco
    except ImportError:
        raise MujocoMissingError("the mujoco world needs MuJoCo: pip install 'spikenav[mujoco]'") from None
    return mujoco


def mujoco_version() -> str:
    """The installed MuJoCo's version string (it decides the physics' numbers).

    Raises
    ------
    MujocoMissingError
        MuJoCo is not installed.
    """
    return str(import_mujoco().__version__)
