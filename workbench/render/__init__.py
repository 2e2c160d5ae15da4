"""Pictures: ray-cast rendering (synthetic captures, previews), contact sheets, virtual cameras,
debug layers and their headless snapshots, all cast on :class:`~workbench.core.rayscene.RayScene`."""

from workbench.render.raycast import Render, Scene, Surface, render, sample_bilinear
from workbench.render.sheet import contact_sheet

__all__ = ["Render", "Scene", "Surface", "contact_sheet", "render", "sample_bilinear"]
