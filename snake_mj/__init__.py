"""snake_mj: a MuJoCo benchmark for the control of planar snake robots.

Importing this package does not import MuJoCo; it only chooses MuJoCo's OpenGL backend
(``MUJOCO_GL=egl`` unless the user set it, see :mod:`snake_mj._gl`) so that any later import of
MuJoCo renders off-screen.
"""

from snake_mj._gl import configure_gl as _configure_gl

__version__ = "0.1.0"
GL_BACKEND = _configure_gl()
