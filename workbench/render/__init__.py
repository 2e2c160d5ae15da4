"""Ray-cast rendering (synthetic captures, previews) on :class:`RayScene`."""

from workbench.render.rays import camera_directions
from workbench.render.raycast import Render, Scene, Surface, render, sample_bilinear
from workbench.render.sheet import contact_sheet

__all__ = ["Render", "Scene", "Surface", "camera_directions", "contact_sheet", "render", "sample_bilinear"]
