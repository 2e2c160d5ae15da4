"""Subjects of a synthetic capture: a head mesh, its 3D landmarks and its albedo.

A subject comes from the generic-head builder (``--subject-seed``), from any mesh file with a
landmark file (``--subject-mesh``, ``--subject-landmarks``), or is the toy ellipsoid head.

Landmark files (JSON or YAML) hold either vertex indices or 3D points, as a mapping
``{name: index | [x, y, z]}`` or as a list (names "0", "1", ... in order, i.e. iBUG-68).
Points are in the mesh file's units and are scaled with it (``scale``, e.g. 10 for a head in cm).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.core.mesh import unit_square_uv
from workbench.core.topology import compact
from workbench.errors import InputError
from workbench.generic.builder import SUBJECT_TESSELLATION, build_head, random_subject
from workbench.generic.model import default_card_path, load_model
from workbench.io.images import read_image
from workbench.io.mesh import read_obj, read_mesh
from workbench.io.yamlfile import read_yaml
from workbench.render.raycast import Surface
from workbench.synth.albedo import SkinParams, random_skin, skin_albedo
from workbench.synth.toyhead import toy_head


@dataclass(frozen=True, eq=False)
class Subject:
    """A head to capture (head frame = world: mm, +y up, +z forward).

    Attributes
    ----------
    name : str.  V : (#V, 3) mm.  F : (#F, 3) int32.
    landmarks : name -> (3,) mm.
    UV, FUV : optional texture atlas ((#T, 2) in [0, 1], (#F, 3)).
    texture : optional (h, w, 3) uint8 albedo image (used instead of the procedural albedo).
    skin : parameters of the procedural albedo.
    """

    name: str
    V: np.ndarray
    F: np.ndarray
    landmarks: dict[str, np.ndarray]
    UV: np.ndarray | None = None
    FUV: np.ndarray | None = None
    texture: np.ndarray | None = None
    skin: SkinParams = field(default_factory=SkinParams)

    def albedo(self):
        """The procedural solid-texture albedo (N, 3) -> (N, 3) of this head."""
        return skin_albedo(self.landmarks, self.skin)

    def surface(self) -> Surface:
        """The head as a renderable surface: its texture if it has one, else the procedural albedo."""
        if self.texture is not None:
            return Surface(self.V, self.F, texture=self.texture, UV=self.UV, FUV=self.FUV)
        return Surface(self.V, self.F, albedo_fn=self.albedo())

    @property
    def landmark_array(self) -> tuple[list[str], np.ndarray]:
        names = list(self.landmarks)
        return names, np.array([self.landmarks[n] for n in names]).reshape(-1, 3)


def toy_subject(seed: int = 0) -> Subject:
    """The toy ellipsoid head (:mod:`workbench.synth.toyhead`) with a seeded skin."""
    V, F, L = toy_head()
    return Subject("toy", V, F, L, skin=random_skin(seed))


def mesh_subject(
    mesh: str | Path,
    landmarks: str | Path,
    *,
    texture: str | Path | None = None,
    scale: float = 1.0,
    keep_vertices: str | None = None,
    seed: int = 0,
) -> Subject:
    """A subject from a mesh file.

    Parameters
    ----------
    mesh : OBJ (UVs are kept when every face has them) or PLY, in units of ``1 / scale`` mm.
    landmarks : landmark file (see the module docstring).
    texture : optional albedo image for the mesh's UVs.
    scale : mesh units -> mm (10 for centimetres).
    keep_vertices : optional vertex index ranges ``"0-14061,21451-24590"`` (inclusive): only
        faces whose three vertices lie in them are kept (drops helper shells of artist meshes).
    seed : seed of the procedural skin.
    """
    mesh = Path(mesh)
    if mesh.suffix.lower() == ".obj":
        V, F, UV, FUV = read_obj(mesh)
    else:
        (V, F), UV, FUV = read_mesh(mesh), None, None
    if not np.isfinite(scale) or scale <= 0:
        raise InputError("--subject-scale", "", f"expected a positive number, got {scale}")
    V = V * scale
    L = read_landmarks(landmarks, V, scale)
    if keep_vertices:
        keep = _ranges(keep_vertices, len(V))
        sel = np.all(keep[F], axis=1)
        if not sel.any():
            raise InputError("--subject-keep-vertices", "", f"no face of {mesh} lies in {keep_vertices}")
        F = F[sel]
        FUV = FUV[sel] if FUV is not None else None
    V, F = _compact(V, F)
    tex = None
    if texture is not None:
        if UV is None:
            raise InputError(mesh, "vt", "--subject-texture needs a mesh with texture coordinates (an OBJ with vt on every face)")
        tex = read_image(texture, field="--subject-texture")
    if UV is not None:
        UV, FUV = unit_square_uv(UV, FUV, rescale=tex is None)
    return Subject(mesh.stem, V, F, L, UV=UV, FUV=FUV, texture=tex, skin=random_skin(seed))


def read_landmarks(path: str | Path, V: np.ndarray, scale: float = 1.0) -> dict[str, np.ndarray]:
    """Landmarks name -> (3,) mm from a file of vertex indices or points (see module docstring)."""
    path = Path(path)
    data = read_yaml(path)
    items = list(data.items()) if isinstance(data, dict) else list(enumerate(data)) if isinstance(data, list) else None
    if not items:
        raise InputError(path, "", "expected a non-empty mapping {name: index | [x, y, z]} or a list")
    out = {}
    for name, v in items:
        name = str(name)
        if isinstance(v, int) and not isinstance(v, bool):
            if not 0 <= v < len(V):
                raise InputError(path, name, f"vertex index {v} out of range 0..{len(V) - 1}")
            out[name] = V[v].copy()
        elif isinstance(v, list) and len(v) == 3 and all(isinstance(c, (int, float)) for c in v):
            out[name] = np.asarray(v, dtype=np.float64) * scale
        else:
            raise InputError(path, name, f"expected a vertex index or [x, y, z], got {v!r}")
    return out


def _ranges(spec: str, n: int) -> np.ndarray:
    keep = np.zeros(n, dtype=bool)
    for part in spec.split(","):
        try:
            a, _, b = part.strip().partition("-")
            lo, hi = int(a), int(b or a)
        except ValueError:
            raise InputError("--subject-keep-vertices", part, "expected ranges like 0-14061,21451-24590") from None
        keep[max(lo, 0) : min(hi, n - 1) + 1] = True
    return keep


def _compact(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop vertices no face uses (ground-truth files hold only the captured surface)."""
    used, F = compact(F, len(V))
    return V[used], F


def built_subject(seed: int) -> Subject:
    """Identity ``seed`` of the generic-head builder, at the subject tessellation (its topology
    differs from the generic model's), with a skin drawn from the same seed."""
    h = build_head(random_subject(seed), **SUBJECT_TESSELLATION)
    return Subject(f"subject_{seed}", h.V, h.F, {k: np.asarray(v, dtype=np.float64) for k, v in h.landmark_points.items()},
                   skin=random_skin(seed))


def generic_subject(seed: int = 0) -> Subject:
    """The shipped generic head (its card's mesh, UVs and landmark vertices) with a seeded skin."""
    m = load_model(default_card_path())
    names, X = m.landmark_positions()
    return Subject("generic", m.V, m.F, dict(zip(names, X)), UV=m.UV, FUV=m.FUV, skin=random_skin(seed))
