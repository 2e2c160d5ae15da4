"""The interactive viewer: debug layers as named Open3D geometries in ``o3d.visualization.draw``.

Every item of every :class:`~workbench.render.layers.Layer` becomes one named geometry (the
layer's name, ``name:k`` when a layer has several items) that the O3DVisualizer's scene panel
toggles; layers with several items and the expression presets are gathered in groups (the
presets start hidden: tick one to see it). Meshes are lit, textured where they have a texture,
lines are unlit ``LineSet``s and landmarks a ``PointCloud``.

Open3D's draw hangs without a display: :func:`display_available` guards it (Linux needs
``DISPLAY`` or ``WAYLAND_DISPLAY``).
"""

from __future__ import annotations

import os
import sys
from typing import Sequence

import numpy as np

from workbench.render.layers import Layer, LineItem, MeshItem, PointItem
from workbench.render.snapshot import framing_camera, framing_sphere


def display_available(environ: dict | None = None, platform: str | None = None) -> bool:
    """Whether a window can open: always on macOS/Windows, on Linux with DISPLAY or WAYLAND_DISPLAY set."""
    env = os.environ if environ is None else environ
    plat = sys.platform if platform is None else platform
    if not plat.startswith("linux"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def o3d_geometry(item):
    """One Open3D legacy geometry and its MaterialRecord for a layer item."""
    # Open3D's visualization (GUI) module loads only when the viewer builds its scene.
    import open3d as o3d
    from open3d.visualization import rendering

    mat = rendering.MaterialRecord()
    if isinstance(item, MeshItem):
        m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(item.V, dtype=np.float64)),
                                      o3d.utility.Vector3iVector(np.asarray(item.F, dtype=np.int32)))
        m.compute_vertex_normals()
        mat.shader = "defaultLit"
        if item.texture is not None:
            uv = np.asarray(item.UV, dtype=np.float64)[np.asarray(item.FUV).reshape(-1)]
            m.triangle_uvs = o3d.utility.Vector2dVector(np.column_stack([uv[:, 0], 1.0 - uv[:, 1]]))
            m.triangle_material_ids = o3d.utility.IntVector(np.zeros(len(item.F), dtype=np.int32))
            mat.albedo_img = o3d.geometry.Image(np.ascontiguousarray(item.texture[..., :3]))
            mat.shader = "defaultUnlit"
        elif item.vertex_colors is not None:
            m.vertex_colors = o3d.utility.Vector3dVector(np.asarray(item.vertex_colors, dtype=np.float64) / 255.0)
        else:
            m.paint_uniform_color(np.asarray(item.color, dtype=np.float64))
        return m, mat
    if isinstance(item, LineItem):
        ls = o3d.geometry.LineSet(o3d.utility.Vector3dVector(np.asarray(item.P, dtype=np.float64)),
                                  o3d.utility.Vector2iVector(np.asarray(item.E, dtype=np.int32)))
        ls.paint_uniform_color(np.asarray(item.color, dtype=np.float64))
        mat.shader, mat.line_width = "unlitLine", 1.5
        return ls, mat
    if isinstance(item, PointItem):
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(item.P, dtype=np.float64)))
        pc.paint_uniform_color(np.asarray(item.color, dtype=np.float64))
        mat.shader, mat.point_size = "defaultUnlit", float(item.size_px)
        return pc, mat
    raise TypeError(f"not a layer item: {type(item).__name__}")


def draw_list(layers: Sequence[Layer]) -> list[dict]:
    """The ``o3d.visualization.draw`` geometry dicts (name, geometry, material, group, is_visible)."""
    out = []
    for L in layers:
        several = len(L.items) > 1
        for k, item in enumerate(L.items):
            geom, mat = o3d_geometry(item)
            out.append({"name": f"{L.name}:{k}" if several else L.name, "geometry": geom, "material": mat,
                        "group": L.group or (L.name if several else ""), "is_visible": L.visible})
    return out


def show(layers: Sequence[Layer], title: str = "workbench view") -> None:
    """Open the viewer (blocks until the window closes). Call only when :func:`display_available`.

    The first view is the snapshot's framing camera (in front of the face, a little to its left
    and above), looking at the centre of the shown meshes.
    """
    import open3d as o3d  # the GUI part of Open3D loads only when a window opens

    shown = [L for L in layers if L.visible] or list(layers)
    cam = framing_camera(shown)
    o3d.visualization.draw(draw_list(layers), title=title, bg_color=(0.12, 0.12, 0.15, 1.0), show_ui=True,
                           lookat=framing_sphere(shown)[0], eye=cam.center, up=-cam.R[1], field_of_view=40.0)
