"""Ray-cast rendering of triangle meshes through the project's camera model.

Every pixel is a ray from the camera centre through the (distorted) pixel, undistorted by
:func:`~workbench.core.rayscene.camera_directions` (exactly, :meth:`Camera.rays`) and cast with
:class:`~workbench.core.rayscene.RayScene` (Open3D / Embree),
so a rendered image obeys exactly the projection every other stage uses: a 3D point projected
with :meth:`Camera.project` lands on the pixel that shows it.

Choices (the paper renders nothing; these are ours):

- Colour per hit comes from, in order of precedence, a texture looked up bilinearly at the
  barycentric UV, per-vertex colours interpolated barycentrically, a solid-texture function of
  the 3D hit point (``albedo_fn``), or a constant colour.
- Shading is Lambert + ambient with one directional light fixed in the WORLD (the same for every
  camera, so a surface point has the same colour in every view — as a diffuse texture should):
  ``rgb = albedo * (ambient + (1 - ambient) * max(0, n . l))`` with the smooth (vertex-normal
  interpolated) normal turned towards the viewer.
- Anti-aliasing: ``supersample = s`` casts s x s rays per pixel (:meth:`Camera.pixel_grid`) and
  averages their colours (background included). The geometry buffers (depth, normal, mask,
  prim, bary) come from one extra ray through each pixel centre, so they are exact, not blends.
- ``depth`` is the camera-frame z of the hit (the depth :meth:`Camera.project` returns), mm.
- Only the pixels that can show the scene cast rays (:func:`scene_box`); the rest is background
  without a ray. With every vertex in front of the camera, the distortion maps each projected
  triangle's outline to a closed curve around its image, so the box of the projected outlines
  holds the scene: the vertices and, on edges longer than :data:`BOX_EDGE_STEP_PX` in the
  image, points along the 3D edge every step. Between two such points the curve leaves their
  chord by the distortion's curvature over the step (hundredths of a pixel for ordinary
  lenses), far inside :data:`BOX_MARGIN_PX`, so the picture is the one the whole image's rays
  give. A mesh reaching behind the camera casts the whole image. The rays inside the box are the
  exact undistortion of each sample position (:func:`~workbench.core.rayscene.camera_directions`,
  cached per camera and box), the rays of the whole image's grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from workbench.core.camera import Camera, projected_box
from workbench.core.mesh import vertex_normals
from workbench.core.rayscene import camera_directions
from workbench.core.rayscene import RayScene

AlbedoFn = Callable[[np.ndarray], np.ndarray]
"""Solid texture: world points (N, 3) mm -> RGB albedo (N, 3) float in [0, 1]."""

DEFAULT_LIGHT = (0.35, 0.45, 1.0)
"""Default world direction TOWARDS the light: in front of the face, up and to the subject's left."""

_CHUNK = 1 << 20

BOX_MARGIN_PX = 2
"""Pixels added around the projected vertices' box (a sub-pixel sample lies within half a pixel
of its pixel centre; the rest covers the distortion's curvature)."""

BOX_EDGE_STEP_PX = 32.0
"""Spacing (px in the image) of the points :func:`scene_box` adds along long projected edges."""

_BOX_MAX_POINTS = 1 << 20
"""More edge points than this (a coarse mesh seen from close by): the whole image is cast."""


@dataclass(frozen=True, eq=False)
class Surface:
    """One mesh of a scene with its material (the first material given wins).

    Attributes
    ----------
    V : (#V, 3) float vertices, mm.  F : (#F, 3) int triangles.
    texture : (h, w, 3) uint8 RGB or (h, w) grey image, with ``UV`` (#T, 2) in [0, 1] (v up, OBJ's convention) and
        ``FUV`` (#F, 3) (defaults to ``F`` when UVs are per vertex).
    vertex_colors : (#V, 3) uint8 or float in [0, 1].
    albedo_fn : solid texture (N, 3) -> (N, 3) in [0, 1].
    color : (3,) RGB in [0, 1] used when nothing else is given.
    """

    V: np.ndarray
    F: np.ndarray
    texture: np.ndarray | None = None
    UV: np.ndarray | None = None
    FUV: np.ndarray | None = None
    vertex_colors: np.ndarray | None = None
    albedo_fn: AlbedoFn | None = None
    color: tuple[float, float, float] = (0.7, 0.7, 0.7)

    def __post_init__(self) -> None:
        object.__setattr__(self, "V", np.asarray(self.V, dtype=np.float64))
        object.__setattr__(self, "F", np.asarray(self.F, dtype=np.int64))
        if self.texture is not None:
            if self.UV is None:
                raise ValueError("a texture needs UV coordinates")
            fuv = self.F if self.FUV is None else np.asarray(self.FUV, dtype=np.int64)
            if fuv.shape != self.F.shape:
                raise ValueError(f"FUV must have the shape of F {self.F.shape}, got {fuv.shape}")
            object.__setattr__(self, "FUV", fuv)
            object.__setattr__(self, "UV", np.asarray(self.UV, dtype=np.float64))
        if self.vertex_colors is not None:
            c = np.asarray(self.vertex_colors)
            c = c / 255.0 if c.dtype == np.uint8 else c.astype(np.float64)
            if c.shape != self.V.shape:
                raise ValueError(f"vertex_colors must have shape {self.V.shape}, got {c.shape}")
            object.__setattr__(self, "vertex_colors", c)


@dataclass(frozen=True)
class Render:
    """A rendered view (H, W = the camera's image size).

    Attributes
    ----------
    rgb : (H, W, 3) uint8 shaded, anti-aliased colour.
    depth : (H, W) float64 camera-frame z of the hit at the pixel centre, mm; ``inf`` on a miss.
    normal : (H, W, 3) float64 unit world normal facing the camera (zeros on a miss).
    mask : (H, W) bool, the pixel-centre ray hit something.
    prim : (H, W) int64 triangle index within its surface, -1 on a miss.
    bary : (H, W, 2) float64 barycentrics (u, v) of the hit: ``p = (1-u-v) V0 + u V1 + v V2``.
    surface : (H, W) int64 index of the surface hit, -1 on a miss.
    """

    rgb: np.ndarray
    depth: np.ndarray
    normal: np.ndarray
    mask: np.ndarray
    prim: np.ndarray
    bary: np.ndarray
    surface: np.ndarray


class Scene:
    """Several surfaces in one ray-casting scene (one BVH), rendered from any camera.

    Parameters
    ----------
    surfaces : the meshes with their materials; their triangles are concatenated in order.
    """

    def __init__(self, surfaces: Sequence[Surface]):
        if not surfaces:
            raise ValueError("a scene needs at least one surface")
        self.surfaces = list(surfaces)
        offsets_v = np.cumsum([0] + [len(s.V) for s in self.surfaces])
        self.face_start = np.cumsum([0] + [len(s.F) for s in self.surfaces])
        V = np.vstack([s.V for s in self.surfaces])
        F = np.vstack([s.F + o for s, o in zip(self.surfaces, offsets_v)])
        self.V, self.F = V, F
        self.vertex_normals = vertex_normals(V, F)
        self.rays = RayScene(V, F)

    def render(
        self,
        camera: Camera,
        *,
        light_dir: Sequence[float] | None = None,
        ambient: float = 0.3,
        supersample: int = 2,
        background: Sequence[float] | np.ndarray = (0, 0, 0),
    ) -> Render:
        """Render the scene as seen by ``camera``.

        Parameters
        ----------
        light_dir : (3,) world direction towards the light (default :data:`DEFAULT_LIGHT`).
        ambient : ambient fraction in [0, 1].
        supersample : s >= 1, s x s colour rays per pixel.
        background : RGB (3,) in 0..255, or an (H, W, 3) uint8 image.
        """
        return self.render_materials(camera, [self.surfaces], light_dir=light_dir, ambient=ambient,
                                     supersample=supersample, background=background)[0]

    def render_materials(
        self,
        camera: Camera,
        materials: Sequence[Sequence[Surface]],
        *,
        light_dir: Sequence[float] | None = None,
        ambient: float = 0.3,
        supersample: int = 2,
        background: Sequence[float] | np.ndarray = (0, 0, 0),
    ) -> list[Render]:
        """One render per entry of ``materials``, each a list of surfaces with this scene's geometry
        (the same V and F, in order) and their own materials, e.g. one head with two textures. The
        rays are traced once; only the colours differ. Options as :meth:`render`."""
        s = int(supersample)
        if s < 1:
            raise ValueError(f"supersample must be >= 1, got {supersample}")
        light = np.asarray(DEFAULT_LIGHT if light_dir is None else light_dir, dtype=np.float64)
        light = light / np.linalg.norm(light)
        bg = _background(background, camera.height, camera.width)
        box = scene_box(self.V, self.F, camera)
        buffers, g, dirs = self._geometry(camera, box)
        # Colour from s x s rays per pixel.
        if s == 1:
            c, cd = g, dirs
        else:
            cd = camera_directions(camera, s, box)
            c = self._cast(camera.center, cd)
        hit = c["prim"] >= 0
        shade = None
        if hit.any():
            n = self._normals(c, cd, hit)
            shade = ambient + (1.0 - ambient) * np.clip(n @ light, 0.0, None)
        x0, y0, x1, y1 = box
        out = []
        for surfaces in materials:
            colour = np.repeat(np.repeat(bg[y0:y1, x0:x1], s, axis=0), s, axis=1).reshape(-1, 3)
            if shade is not None:
                colour[hit] = 255.0 * self._albedo(c, cd, hit, camera.center, surfaces) * shade[:, None]
            rgb = bg.copy()
            rgb[y0:y1, x0:x1] = colour.reshape(y1 - y0, s, x1 - x0, s, 3).mean(axis=(1, 3))
            out.append(Render(rgb=np.clip(np.rint(rgb), 0, 255).astype(np.uint8), **buffers))
        return out

    def _geometry(self, camera: Camera, box: tuple[int, int, int, int]) -> tuple[dict, dict, np.ndarray]:
        """The geometry buffers of :class:`Render` (depth, normal, mask, prim, bary, surface) from
        one ray through each pixel centre of ``box``; also those rays' hits and directions."""
        W, H = camera.width, camera.height
        x0, y0, x1, y1 = box
        # Flat indices of the box's pixels in the image, row-major like the box's rays.
        inside = (np.arange(y0, y1)[:, None] * W + np.arange(x0, x1)[None, :]).reshape(-1)
        dirs = camera_directions(camera, 1, box)
        g = self._cast(camera.center, dirs)
        hit_c = g["prim"] >= 0
        at = inside[hit_c]
        mask = np.zeros(H * W, dtype=bool)
        mask[at] = True
        depth = np.full(H * W, np.inf)
        depth[at] = g["t"][hit_c] * (dirs[hit_c].astype(np.float64) @ camera.R[2])
        normal = np.zeros((H * W, 3))
        normal[at] = self._normals(g, dirs, hit_c)
        surf = np.full(H * W, -1, dtype=np.int64)
        prim = np.full(H * W, -1, dtype=np.int64)
        surf[at] = np.searchsorted(self.face_start, g["prim"][hit_c], side="right") - 1
        prim[at] = g["prim"][hit_c] - self.face_start[surf[at]]
        bary = np.zeros((H * W, 2), dtype=g["bary"].dtype)
        bary[at] = g["bary"][hit_c]
        buffers = {"depth": depth.reshape(H, W), "normal": normal.reshape(H, W, 3), "mask": mask.reshape(H, W),
                   "prim": prim.reshape(H, W), "bary": bary.reshape(H, W, 2), "surface": surf.reshape(H, W)}
        return buffers, g, dirs

    # ------------------------------------------------------------------ internals
    def _cast(self, origin: np.ndarray, dirs: np.ndarray) -> dict[str, np.ndarray]:
        out = {"t": [], "prim": [], "bary": []}
        for a in range(0, len(dirs), _CHUNK):
            h = self.rays.cast(origin, dirs[a : a + _CHUNK])
            out["t"].append(h.t)
            out["prim"].append(h.prim)
            out["bary"].append(h.bary)
        return {k: np.concatenate(v) for k, v in out.items()}

    def _normals(self, c: dict, dirs: np.ndarray, hit: np.ndarray) -> np.ndarray:
        """Smooth unit normals at the hits, turned to face the ray's origin."""
        tri = self.F[c["prim"][hit]]
        u, v = c["bary"][hit, 0:1], c["bary"][hit, 1:2]
        VN = self.vertex_normals
        n = (1 - u - v) * VN[tri[:, 0]] + u * VN[tri[:, 1]] + v * VN[tri[:, 2]]
        n /= np.maximum(np.sqrt(np.einsum("ij,ij->i", n, n))[:, None], 1e-12)
        flip = np.einsum("ij,ij->i", n, dirs[hit]) > 0
        n[flip] *= -1
        return n

    def _albedo(self, c: dict, dirs: np.ndarray, hit: np.ndarray, origin: np.ndarray, surfaces: Sequence[Surface]) -> np.ndarray:
        """(#hit, 3) albedo in [0, 1] of every hit sample, by the material of its surface in ``surfaces``."""
        gprim = c["prim"][hit]
        sid = np.searchsorted(self.face_start, gprim, side="right") - 1
        bary = c["bary"][hit]
        out = np.empty((len(gprim), 3))
        for k, srf in enumerate(surfaces):
            sel = sid == k
            if not sel.any():
                continue
            p = gprim[sel] - self.face_start[k]
            u, v = bary[sel, 0:1], bary[sel, 1:2]
            w = np.hstack([1 - u - v, u, v])
            if srf.texture is not None:
                uv = np.einsum("ij,ijk->ik", w, srf.UV[srf.FUV[p]])
                a = sample_bilinear(srf.texture, uv) / 255.0
                out[sel] = a[:, None] if a.ndim == 1 else a  # a grey texture is grey in every channel
            elif srf.vertex_colors is not None:
                out[sel] = np.einsum("ij,ijk->ik", w, srf.vertex_colors[srf.F[p]])
            elif srf.albedo_fn is not None:
                pts = origin + c["t"][hit][sel, None] * dirs[hit][sel].astype(np.float64)
                out[sel] = np.clip(srf.albedo_fn(pts), 0.0, 1.0)
            else:
                out[sel] = srf.color
        return out


def render(
    V: np.ndarray,
    F: np.ndarray,
    camera: Camera,
    *,
    light_dir: Sequence[float] | None = None,
    ambient: float = 0.3,
    supersample: int = 2,
    background: Sequence[float] | np.ndarray = (0, 0, 0),
    **material,
) -> Render:
    """Render one mesh (see :meth:`Scene.render` for the lighting, sampling and background).

    Parameters
    ----------
    V : (#V, 3) mm, F : (#F, 3), camera : the project's :class:`Camera` (K, distortion, R, t).
    material : the :class:`Surface`'s material keywords (``texture`` with ``UV``/``FUV``,
        ``vertex_colors``, ``albedo_fn`` or ``color``), passed to it unchanged.

    Returns
    -------
    :class:`Render` with rgb, depth, normal, mask, prim, bary (and surface, all 0 or -1).
    """
    srf = Surface(V, F, **material)
    return Scene([srf]).render(camera, light_dir=light_dir, ambient=ambient, supersample=supersample, background=background)


def scene_box(V: np.ndarray, F: np.ndarray, camera: Camera) -> tuple[int, int, int, int]:
    """Pixel box ``(x0, y0, x1, y1)`` outside which the mesh (V (#V, 3) mm, F (#F, 3)) cannot show:
    the box of its projected triangle outlines plus :data:`BOX_MARGIN_PX` (module notes), or the
    whole image when a vertex is behind the camera."""
    whole = (0, 0, camera.width, camera.height)
    V = np.asarray(V, dtype=np.float64)
    uv, z = camera.project(V)
    if len(V) == 0 or not np.all(z > 0) or not np.all(np.isfinite(uv)):
        return whole
    points = [uv]
    corners = uv[F]
    for a, b in ((0, 1), (1, 2), (2, 0)):
        length = np.linalg.norm(corners[:, a] - corners[:, b], axis=1)
        long = np.flatnonzero(length > BOX_EDGE_STEP_PX)
        if not len(long):
            continue
        n = int(np.ceil(length[long].max() / BOX_EDGE_STEP_PX))
        if n * len(long) > _BOX_MAX_POINTS:
            return whole
        t = np.linspace(0.0, 1.0, n + 1)[1:-1, None, None]
        along = (1 - t) * V[F[long, a]] + t * V[F[long, b]]
        points.append(camera.project(along.reshape(-1, 3))[0])
    x0, y0, x1, y1 = (int(c) for c in projected_box(np.vstack(points), camera, BOX_MARGIN_PX))
    return (x0, y0, max(x0, x1), max(y0, y1))


def sample_bilinear(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Bilinear texture lookup with clamped edges.

    Parameters
    ----------
    image : (h, w, C) or (h, w) array.
    uv : (N, 2) texture coordinates, u right, v UP, texel centres at ((i + 0.5) / w, 1 - (j + 0.5) / h).

    Returns
    -------
    (N, C) or (N,) float64 values.
    """
    img = np.asarray(image)
    h, w = img.shape[:2]
    flat = img.reshape(h * w, -1)  # texels gathered in their own dtype, converted after the gather
    x = np.clip(uv[:, 0] * w - 0.5, 0, w - 1)
    y = np.clip((1.0 - uv[:, 1]) * h - 0.5, 0, h - 1)
    x0 = np.minimum(np.floor(x).astype(np.int64), w - 2 if w > 1 else 0)
    y0 = np.minimum(np.floor(y).astype(np.int64), h - 2 if h > 1 else 0)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]

    def at(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return np.take(flat, rows * w + cols, axis=0).astype(np.float64)

    top = at(y0, x0) * (1 - fx) + at(y0, x1) * fx
    bot = at(y1, x0) * (1 - fx) + at(y1, x1) * fx
    out = top * (1 - fy) + bot * fy
    return out if img.ndim == 3 else out[:, 0]


def _background(background, H: int, W: int) -> np.ndarray:
    b = np.asarray(background, dtype=np.float64)
    if b.shape == (3,):
        return np.broadcast_to(b, (H, W, 3)).copy()
    if b.shape != (H, W, 3):
        raise ValueError(f"background must be an RGB triple or an ({H}, {W}, 3) image, got shape {b.shape}")
    return b.copy()
