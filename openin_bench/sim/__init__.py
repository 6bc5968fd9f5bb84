"""The renderer: the only package that imports sapien."""

from .renderer import SceneRenderer, build

__all__ = ["SceneRenderer", "build"]
