"""Offscreen rendering that works on a headless machine whatever was imported first.

MuJoCo picks its OpenGL backend once, when ``mujoco`` is first imported, from ``MUJOCO_GL``;
``mol_torchrl`` sets ``MUJOCO_GL=egl`` where there is no display, but a program that imported
torchrl (which imports mujoco) or mujoco before mol_torchrl got GLFW, which needs a display. So
on a machine without one, :func:`offscreen_renderer` builds ``mujoco.Renderer`` on an EGL context
(Mesa's software EGL where there is no GPU) whatever MuJoCo picked: the Renderer looks its context
class up in ``mujoco.rendering.classic.gl_context`` when it is built, so the class is swapped
there for the construction only.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import mujoco


def headless() -> bool:
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


@contextmanager
def _egl_contexts():
    import mujoco.egl  # noqa: F401  (sets PyOpenGL's platform to EGL before OpenGL is imported)
    from mujoco.rendering.classic import gl_context

    chosen = getattr(gl_context, "GLContext", None)
    gl_context.GLContext = mujoco.egl.GLContext
    try:
        yield
    finally:
        gl_context.GLContext = chosen


def offscreen_renderer(model: mujoco.MjModel, height: int = 240, width: int = 320) -> mujoco.Renderer:
    """``mujoco.Renderer(model, height, width)``, on EGL when there is no display and MuJoCo
    picked another backend."""
    from mujoco.rendering.classic import gl_context

    if headless() and getattr(gl_context, "GLContext", None).__module__ != "mujoco.egl":
        with _egl_contexts():
            return mujoco.Renderer(model, height, width)
    return mujoco.Renderer(model, height, width)
