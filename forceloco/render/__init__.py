"""Offscreen rendering of Go1 rollouts (videos, stills) with the applied force drawn, and the
interactive viewer."""


class RenderError(RuntimeError):
    """No OpenGL context could be made for rendering, or there is no display for the viewer."""
