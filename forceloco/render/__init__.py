"""Offscreen rendering of Go1 rollouts (videos, stills) with the applied force drawn, and the
interactive viewer."""

from forceloco.errors import ForcelocoError


class RenderError(ForcelocoError, RuntimeError):
    """No OpenGL context could be made for rendering, or there is no display for the viewer."""
