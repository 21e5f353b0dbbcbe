"""Choose MuJoCo's OpenGL backend before MuJoCo is first imported.

Runs are headless: unless the user set ``MUJOCO_GL`` themselves, snake_mj sets it to ``egl``
(NVIDIA's EGL on GPU machines, Mesa's software EGL elsewhere). If no EGL library can be loaded,
importing MuJoCo with ``MUJOCO_GL=egl`` would fail for everything, rendering or not, so the
backend is then set to ``disable`` and :mod:`snake_mj.outputs.render` reports which packages provide EGL.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

EGL_PACKAGES = (
    "libegl1 libegl-mesa0 libgl1-mesa-dri (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri)"
)


def egl_library_available() -> bool:
    """True when a libEGL shared library can be loaded."""
    for name in ("libEGL.so.1", ctypes.util.find_library("EGL")):
        if not name:
            continue
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False


def configure_gl() -> str:
    """Set ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) if the user did not; return the backend."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    backend = "egl" if egl_library_available() else "disable"
    os.environ["MUJOCO_GL"] = backend
    if backend == "egl":
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    return backend
