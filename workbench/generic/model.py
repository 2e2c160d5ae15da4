"""The generic head model: its card on disk and :class:`GenericModel` in memory.

A model card is a YAML file beside the mesh. Everything in the card is in millimetres in the
head frame (+y up, +z out of the face, +x to the subject's left); the mesh file may be in
other units (``mesh_units``) and is scaled to mm on load. Per-vertex arrays (jaw weights,
region vertex sets, the UV atlas) live in a compact side file (``arrays``, an ``.npz``) so
the card stays readable::

    format: workbench-generic-model/1
    mesh: generic_head.ply          # OBJ or PLY, relative to the card (or absolute)
    mesh_units: mm                  # mm | cm | m
    arrays: generic_head.npz        # jaw_weights (#V,), uv (#T,2), fuv (#F,3), region_<name> (k,)
    uv_from_mesh: false             # true: take UVs from the OBJ's vt records instead of the npz
    landmarks: {"0": 1234, ..., ear_l_lobule: 4321}   # landmark name -> vertex index
    jaw_axis: [[x, y, z], [x, y, z]]                   # right and left temporomandibular joint
    muscles:
    - {name: zygomatic_major_l, type: linear, attachment: [..], insertion: [..],
       zone_deg: 40, rs_mm: 20, rf_mm: 45}
    - {name: orbicularis_oris, type: sphincter, center: [..],
       axes: [[major], [minor], [normal]], semi_axes_mm: [30, 14]}
    - {name: platysma_l, type: sheet, attachment: [..], insertion: [..], width_axis: [..],
       width_mm: 30, rf_mm: 80, depth_mm: 10}

Loading validates everything (indices in range, weights in [0, 1], axes orthonormal, Rs < Rf,
positive semi-axes, muscles named and in mirrored ``_l``/``_r`` pairs) and raises
:class:`~workbench.errors.InputError` naming the card and the field at fault.

Choices: ``warp`` scales a linear muscle's Rs/Rf by how much the map stretches the muscle
(|f(V2) - f(V1)| / |V2 - V1|), and moves a sphincter through its moved centre and axis end
points (axes re-orthonormalised, Gram-Schmidt from the major axis); a sheet muscle through its
moved edge midpoints and one end of its insertion edge (width and width axis from that end,
made orthogonal to the fibres; Rf scaled like a linear muscle's).
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Literal, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from workbench.errors import InputError
from workbench.io.mesh import read_mesh, read_obj, write_ply
from workbench.io.yamlfile import parse, read_yaml, write_yaml
from workbench.landmarks.scheme import NAMES

FORMAT = "workbench-generic-model/1"
UNITS_TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}
REQUIRED_REGIONS = ("skull", "eyeballs", "mouth_cavity", "face")


# --------------------------------------------------------------------------- in memory
@dataclass(frozen=True)
class LinearMuscle:
    """Waters linear muscle, Eq. (7)-(10): pulls skin in a cone towards its bony attachment.

    Attributes
    ----------
    name : str
    attachment : (3,) V1 on bone, mm.
    insertion : (3,) V2 in the skin, mm.
    zone_deg : Omega, full angle of the zone of influence around V1 -> V2, degrees.
    rs_mm, rf_mm : fall-off start Rs and finish Rf radii from V1, mm (0 <= Rs < Rf).
    """

    name: str
    attachment: np.ndarray
    insertion: np.ndarray
    zone_deg: float
    rs_mm: float
    rf_mm: float


@dataclass(frozen=True)
class Sphincter:
    """Elliptic sphincter muscle, Eq. (11).

    Attributes
    ----------
    name : str
    center : (3,) C, mm.
    axes : (3, 3) rows = major, minor, normal unit vectors (orthonormal).
    semi_axes_mm : (2,) (l_M, l_m), mm.
    """

    name: str
    center: np.ndarray
    axes: np.ndarray
    semi_axes_mm: np.ndarray


@dataclass(frozen=True)
class SheetMuscle:
    """Waters sheet muscle: parallel fibres over a rectangular zone, pulling along one direction.

    Attributes
    ----------
    name : str
    attachment : (3,) midpoint of the fibres' bony (fixed) edge, mm.
    insertion : (3,) midpoint of their skin edge, mm; the fibres run insertion -> attachment.
    width_axis : (3,) unit vector across the fibres (orthogonal to attachment - insertion).
    width_mm : the sheet's full width W, mm.
    rf_mm : fall-off end along the fibres, measured from the attachment edge (> |V2 - V1|), mm.
    depth_mm : half-thickness of the slab around the sheet the muscle reaches, mm.
    """

    name: str
    attachment: np.ndarray
    insertion: np.ndarray
    width_axis: np.ndarray
    width_mm: float
    rf_mm: float
    depth_mm: float


Muscle = Union[LinearMuscle, Sphincter, SheetMuscle]


@dataclass(frozen=True)
class GenericModel:
    """A generic head: mesh, UV atlas, landmarks, jaw, regions and muscles (all mm, head frame).

    Attributes
    ----------
    V : (#V, 3) float64 vertex positions, mm.
    F : (#F, 3) int32 triangles (counter-clockwise seen from outside).
    UV : (#T, 2) float64 texture coordinates; FUV : (#F, 3) int32 texture triangles.
    landmarks : name -> vertex index (names from :mod:`workbench.landmarks.scheme`).
    jaw_weights : (#V,) float64 in [0, 1], how much each vertex turns with the jaw.
    jaw_axis : (2, 3) float64, the two temporomandibular joints (subject's right, left).
    regions : name -> (k,) int64 sorted vertex indices ("skull", "eyeballs", "mouth_cavity", "face", ...).
    muscles : list of :class:`LinearMuscle` / :class:`Sphincter` / :class:`SheetMuscle`.
    """

    V: np.ndarray
    F: np.ndarray
    UV: np.ndarray
    FUV: np.ndarray
    landmarks: dict[str, int]
    jaw_weights: np.ndarray
    jaw_axis: np.ndarray
    regions: dict[str, np.ndarray]
    muscles: list[Muscle] = field(default_factory=list)

    def landmark_positions(self, names: list[str] | None = None) -> tuple[list[str], np.ndarray]:
        """Names and (n, 3) positions of landmarks (all, in card order, when ``names`` is None)."""
        names = list(self.landmarks) if names is None else list(names)
        return names, self.V[[self.landmarks[n] for n in names]]

    def muscle(self, name: str) -> Muscle:
        """The muscle called ``name`` (KeyError if absent)."""
        for m in self.muscles:
            if m.name == name:
                return m
        raise KeyError(name)

    def warp(self, f: Callable[[np.ndarray], np.ndarray]) -> "GenericModel":
        """A new model with every geometric part moved by the point map ``f: (N, 3) -> (N, 3)``.

        Vertices, jaw axis, muscle attachment/insertion and sphincter centre are mapped
        directly; a sphincter's axes and semi-axes come from its mapped axis end points;
        linear muscles' Rs/Rf scale with the muscle's length change. Topology, UVs,
        landmark indices, weights and regions are unchanged.
        """
        V = np.asarray(f(self.V), dtype=np.float64)
        jaw_axis = np.asarray(f(self.jaw_axis), dtype=np.float64)
        muscles: list[Muscle] = []
        for m in self.muscles:
            if isinstance(m, SheetMuscle):
                half = 0.5 * m.width_mm * np.asarray(m.width_axis, dtype=np.float64)
                a, b, e = np.asarray(f(np.stack([m.attachment, m.insertion, m.insertion + half])), dtype=np.float64)
                old = np.linalg.norm(m.insertion - m.attachment)
                s = np.linalg.norm(b - a) / old if old > 0 else 1.0
                u = (a - b) / np.linalg.norm(a - b)
                w = (e - b) - ((e - b) @ u) * u
                nw = np.linalg.norm(w)
                muscles.append(replace(m, attachment=a, insertion=b, width_axis=w / nw, width_mm=2.0 * nw, rf_mm=m.rf_mm * s))
            elif isinstance(m, LinearMuscle):
                a, b = np.asarray(f(np.stack([m.attachment, m.insertion])), dtype=np.float64)
                old = np.linalg.norm(m.insertion - m.attachment)
                s = np.linalg.norm(b - a) / old if old > 0 else 1.0
                muscles.append(replace(m, attachment=a, insertion=b, rs_mm=m.rs_mm * s, rf_mm=m.rf_mm * s))
            else:
                lM, lm = m.semi_axes_mm
                pts = np.stack([m.center, m.center + lM * m.axes[0], m.center + lm * m.axes[1]])
                c, pM, pm = np.asarray(f(pts), dtype=np.float64)
                major, minor = pM - c, pm - c
                nM = np.linalg.norm(major)
                u = major / nM
                minor_o = minor - (minor @ u) * u
                v = minor_o / np.linalg.norm(minor_o)
                n = np.cross(u, v)
                if n @ m.axes[2] < 0:  # keep the normal's side when the map mirrors
                    n = -n
                muscles.append(replace(m, center=c, axes=np.stack([u, v, n]), semi_axes_mm=np.array([nM, np.linalg.norm(minor_o)])))
        return replace(self, V=V, jaw_axis=jaw_axis, muscles=muscles)


# --------------------------------------------------------------------------- card schema
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _LinearCard(_Strict):
    name: str
    type: Literal["linear"]
    attachment: list[float] = Field(min_length=3, max_length=3)
    insertion: list[float] = Field(min_length=3, max_length=3)
    zone_deg: float
    rs_mm: float
    rf_mm: float


class _SphincterCard(_Strict):
    name: str
    type: Literal["sphincter"]
    center: list[float] = Field(min_length=3, max_length=3)
    axes: list[list[float]]
    semi_axes_mm: list[float] = Field(min_length=2, max_length=2)


class _SheetCard(_Strict):
    name: str
    type: Literal["sheet"]
    attachment: list[float] = Field(min_length=3, max_length=3)
    insertion: list[float] = Field(min_length=3, max_length=3)
    width_axis: list[float] = Field(min_length=3, max_length=3)
    width_mm: float
    rf_mm: float
    depth_mm: float


class _Card(_Strict):
    format: Literal["workbench-generic-model/1"]
    mesh: str
    mesh_units: Literal["mm", "cm", "m"] = "mm"
    arrays: str
    uv_from_mesh: bool = False
    landmarks: dict[str, int]
    jaw_axis: list[list[float]]
    muscles: list[dict]


def default_card_path() -> Path:
    """Path of the shipped generic head's card (``workbench/data/generic_head/generic_head.yaml``)."""
    return Path(__file__).resolve().parent.parent / "data" / "generic_head" / "generic_head.yaml"


def _resolve(card: Path, rel: str) -> Path:
    p = Path(rel)
    return p if p.is_absolute() else card.parent / p


def load_model(card_path: str | Path) -> GenericModel:
    """Read and validate a model card and the files it names.

    Raises
    ------
    InputError
        Naming the card and the field at fault, for any missing file or invalid value.
    """
    card_path = Path(card_path)
    c = parse(_Card, read_yaml(card_path), card_path)
    V, F, UVm, FUVm = _read_card_mesh(card_path, c)
    nV = len(V)
    arrays = _read_card_arrays(card_path, c)
    UV, FUV = _card_atlas(card_path, c, arrays, UVm, FUVm, F)
    landmarks = _card_landmarks(card_path, c, nV)
    w, jaw_axis = _card_jaw(card_path, c, arrays, nV)
    regions = _card_regions(card_path, arrays, nV)
    muscles = [_parse_muscle(card_path, i, m) for i, m in enumerate(c.muscles)]
    _check_muscle_names(card_path, muscles)
    return GenericModel(V=V, F=F, UV=UV, FUV=FUV.astype(np.int32), landmarks=landmarks, jaw_weights=w,
                        jaw_axis=jaw_axis, regions=regions, muscles=muscles)


def _read_card_mesh(card_path: Path, c: _Card):
    """(V (#V, 3) mm, F (#F, 3), UV or None, FUV or None) of the card's mesh file (UVs from OBJ only)."""
    mesh_path = _resolve(card_path, c.mesh)
    if not mesh_path.is_file():
        raise InputError(card_path, "mesh", f"mesh file {mesh_path} not found")
    UVm = FUVm = None
    if mesh_path.suffix.lower() == ".obj":
        V, F, UVm, FUVm = read_obj(mesh_path)
    else:
        V, F = read_mesh(mesh_path)
    return V * UNITS_TO_MM[c.mesh_units], F, UVm, FUVm


def _read_card_arrays(card_path: Path, c: _Card) -> dict[str, np.ndarray]:
    """The card's ``.npz`` arrays by name."""
    arr_path = _resolve(card_path, c.arrays)
    if not arr_path.is_file():
        raise InputError(card_path, "arrays", f"arrays file {arr_path} not found")
    try:
        with np.load(arr_path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:  # a truncated .npz is a BadZipFile
        raise InputError(card_path, "arrays", f"cannot read {arr_path} as .npz ({e})") from None


def _card_atlas(card_path: Path, c: _Card, arrays: dict, UVm, FUVm, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The UV atlas (UV (#T, 2), FUV (#F, 3)): the mesh file's with ``uv_from_mesh``, else the arrays'."""
    if c.uv_from_mesh:
        if UVm is None:
            raise InputError(card_path, "uv_from_mesh", "the mesh file has no texture coordinates on every face")
        UV, FUV = UVm, FUVm
    else:
        for k in ("uv", "fuv"):
            if k not in arrays:
                raise InputError(card_path, f"arrays.{k}", "missing (or set uv_from_mesh: true)")
        UV, FUV = np.asarray(arrays["uv"], dtype=np.float64), arrays["fuv"]
    if UV.ndim != 2 or UV.shape[1] != 2 or not np.all(np.isfinite(UV)):
        raise InputError(card_path, "arrays.uv", f"expected finite (#T, 2) texture coordinates, got shape {UV.shape}")
    if FUV.shape != F.shape or not np.issubdtype(FUV.dtype, np.integer) or FUV.min() < 0 or FUV.max() >= len(UV):
        raise InputError(card_path, "arrays.fuv", f"expected (#F, 3) = {F.shape} indices into the {len(UV)} texture coordinates")
    return UV, FUV


def _card_landmarks(card_path: Path, c: _Card, nV: int) -> dict[str, int]:
    """Landmark name -> vertex index, names from the landmark scheme, indices in range."""
    landmarks: dict[str, int] = {}
    for name, idx in c.landmarks.items():
        if name not in NAMES:
            raise InputError(card_path, f"landmarks.{name}", "unknown landmark name (iBUG '0'..'67' or ear_<r|l>_<tragus|helix_top|lobule>)")
        if not 0 <= idx < nV:
            raise InputError(card_path, f"landmarks.{name}", f"vertex index {idx} out of range 0..{nV - 1}")
        landmarks[name] = int(idx)
    return landmarks


def _card_jaw(card_path: Path, c: _Card, arrays: dict, nV: int) -> tuple[np.ndarray, np.ndarray]:
    """(jaw weights (#V,) in [0, 1], jaw axis (2, 3) mm: two distinct joint points)."""
    if "jaw_weights" not in arrays:
        raise InputError(card_path, "arrays.jaw_weights", "missing")
    w = np.asarray(arrays["jaw_weights"], dtype=np.float64)
    if w.shape != (nV,):
        raise InputError(card_path, "arrays.jaw_weights", f"expected shape ({nV},), got {w.shape}")
    if not np.all(np.isfinite(w)) or w.min() < 0 or w.max() > 1:
        raise InputError(card_path, "arrays.jaw_weights", "weights must lie in [0, 1]")
    jaw_axis = np.asarray(c.jaw_axis, dtype=np.float64)
    if jaw_axis.shape != (2, 3) or not np.all(np.isfinite(jaw_axis)):
        raise InputError(card_path, "jaw_axis", f"expected two 3D points, got shape {jaw_axis.shape}")
    if np.linalg.norm(jaw_axis[1] - jaw_axis[0]) < 1.0:
        raise InputError(card_path, "jaw_axis", "the two joint points coincide (degenerate axis)")
    return w, jaw_axis


def _card_regions(card_path: Path, arrays: dict, nV: int) -> dict[str, np.ndarray]:
    """Region name -> sorted unique vertex indices, from the ``region_<name>`` arrays; the required ones present."""
    regions: dict[str, np.ndarray] = {}
    for k in sorted(arrays):
        if k.startswith("region_"):
            r = arrays[k]
            name = k[len("region_"):]
            if r.ndim != 1 or not np.issubdtype(r.dtype, np.integer) or (len(r) and (r.min() < 0 or r.max() >= nV)):
                raise InputError(card_path, f"arrays.{k}", f"expected a 1D array of vertex indices in 0..{nV - 1}")
            regions[name] = np.unique(r).astype(np.int64)
    for name in REQUIRED_REGIONS:
        if name not in regions:
            raise InputError(card_path, f"arrays.region_{name}", "required region is missing")
    return regions


def _parse_muscle(card: Path, i: int, m: dict) -> Muscle:
    where = f"muscles[{i}]"
    if not isinstance(m, dict):
        raise InputError(card, where, "expected a mapping")
    kind = m.get("type")
    if kind == "linear":
        mc = parse(_LinearCard, m, card, prefix=where)
        where = f"muscles.{mc.name}"
        a, b = np.array(mc.attachment, dtype=np.float64), np.array(mc.insertion, dtype=np.float64)
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise InputError(card, where, "attachment and insertion must be finite")
        if np.linalg.norm(b - a) < 1e-3:
            raise InputError(card, f"{where}.insertion", "coincides with the attachment (degenerate muscle axis)")
        if not 0 < mc.zone_deg <= 180:
            raise InputError(card, f"{where}.zone_deg", f"must lie in (0, 180], got {mc.zone_deg}")
        if not 0 <= mc.rs_mm < mc.rf_mm:
            raise InputError(card, f"{where}.rs_mm", f"need 0 <= rs_mm < rf_mm, got rs {mc.rs_mm}, rf {mc.rf_mm}")
        return LinearMuscle(mc.name, a, b, float(mc.zone_deg), float(mc.rs_mm), float(mc.rf_mm))
    if kind == "sphincter":
        mc = parse(_SphincterCard, m, card, prefix=where)
        where = f"muscles.{mc.name}"
        axes = np.asarray(mc.axes, dtype=np.float64)
        if axes.shape != (3, 3) or not np.all(np.isfinite(axes)):
            raise InputError(card, f"{where}.axes", f"expected 3 rows of 3 numbers, got shape {axes.shape}")
        if np.abs(axes @ axes.T - np.eye(3)).max() > 1e-3:
            raise InputError(card, f"{where}.axes", "rows (major, minor, normal) must be orthonormal unit vectors")
        s = np.asarray(mc.semi_axes_mm, dtype=np.float64)
        if not np.all(s > 0):
            raise InputError(card, f"{where}.semi_axes_mm", f"semi-axes must be positive, got {s.tolist()}")
        return Sphincter(mc.name, np.array(mc.center, dtype=np.float64), axes, s)
    if kind == "sheet":
        mc = parse(_SheetCard, m, card, prefix=where)
        where = f"muscles.{mc.name}"
        a, b, w = (np.array(x, dtype=np.float64) for x in (mc.attachment, mc.insertion, mc.width_axis))
        if not all(np.all(np.isfinite(x)) for x in (a, b, w)):
            raise InputError(card, where, "attachment, insertion and width_axis must be finite")
        L = np.linalg.norm(a - b)
        if L < 1e-3:
            raise InputError(card, f"{where}.insertion", "coincides with the attachment (degenerate fibres)")
        if abs(np.linalg.norm(w) - 1.0) > 1e-3 or abs(w @ (a - b)) / L > 1e-3:
            raise InputError(card, f"{where}.width_axis", "must be a unit vector across the fibres")
        if not (mc.width_mm > 0 and mc.depth_mm > 0 and mc.rf_mm > L):
            raise InputError(card, where, f"need width_mm > 0, depth_mm > 0, rf_mm > |insertion - attachment| = {L:.3f}")
        return SheetMuscle(mc.name, a, b, w, float(mc.width_mm), float(mc.rf_mm), float(mc.depth_mm))
    raise InputError(card, f"{where}.type", f"expected 'linear', 'sphincter' or 'sheet', got {kind!r}")


def _check_muscle_names(card: Path, muscles: list[Muscle]) -> None:
    names = [m.name for m in muscles]
    for n in names:
        if not n or not n.replace("_", "").isalnum():
            raise InputError(card, "muscles", f"muscle name {n!r} must be a non-empty identifier")
        if names.count(n) > 1:
            raise InputError(card, f"muscles.{n}", "duplicate muscle name")
    for n in names:
        for a, b in (("_l", "_r"), ("_r", "_l")):
            if n.endswith(a) and n[: -len(a)] + b not in names:
                raise InputError(card, f"muscles.{n}", f"has no mirrored partner {n[: -len(a)] + b!r}")


# --------------------------------------------------------------------------- writing
def _muscle_card(m: Muscle) -> dict:
    r = lambda a: [round(float(x), 6) for x in np.asarray(a).reshape(-1)]  # noqa: E731
    if isinstance(m, SheetMuscle):
        return {"name": m.name, "type": "sheet", "attachment": r(m.attachment), "insertion": r(m.insertion),
                "width_axis": r(m.width_axis), "width_mm": round(float(m.width_mm), 6), "rf_mm": round(float(m.rf_mm), 6),
                "depth_mm": round(float(m.depth_mm), 6)}
    if isinstance(m, LinearMuscle):
        return {"name": m.name, "type": "linear", "attachment": r(m.attachment), "insertion": r(m.insertion),
                "zone_deg": round(float(m.zone_deg), 6), "rs_mm": round(float(m.rs_mm), 6), "rf_mm": round(float(m.rf_mm), 6)}
    return {"name": m.name, "type": "sphincter", "center": r(m.center),
            "axes": [r(a) for a in m.axes], "semi_axes_mm": r(m.semi_axes_mm)}


@dataclass(frozen=True)
class CardContents:
    """What a card records besides its mesh file: landmarks, jaw, regions, muscles, optional atlas.

    Attributes
    ----------
    landmarks : name -> vertex index.  jaw_weights : (#V,) in [0, 1].  jaw_axis : (2, 3) mm.
    regions : name -> vertex indices.  muscles : the muscles, mm.
    UV : (#T, 2), FUV : (#F, 3), or None to take the texture coordinates from the (OBJ) mesh.
    """

    landmarks: dict[str, int]
    jaw_weights: np.ndarray
    jaw_axis: np.ndarray
    regions: dict[str, np.ndarray]
    muscles: list[Muscle]
    UV: np.ndarray | None = None
    FUV: np.ndarray | None = None


def write_card(card_path: str | Path, mesh: str | Path, contents: CardContents, mesh_units: str = "mm") -> None:
    """Write a card (YAML + ``<stem>.npz``) for an existing mesh file, e.g. an artist-made head.

    ``mesh`` is stored as given (relative paths are relative to the card). Without
    ``contents.UV`` the card takes the texture coordinates from the (OBJ) mesh
    (``uv_from_mesh: true``). All coordinates are mm whatever ``mesh_units`` says about the mesh file.
    """
    c = contents
    card_path = Path(card_path)
    card_path.parent.mkdir(parents=True, exist_ok=True)
    stem = card_path.stem
    arrays = {"jaw_weights": np.asarray(c.jaw_weights, dtype=np.float32)}
    if c.UV is not None:
        arrays["uv"] = np.asarray(c.UV, dtype=np.float32)
        arrays["fuv"] = np.asarray(c.FUV, dtype=np.int32)
    for name in sorted(c.regions):
        arrays[f"region_{name}"] = np.asarray(c.regions[name], dtype=np.int32)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    (card_path.parent / f"{stem}.npz").write_bytes(buf.getvalue())
    card = {
        "format": FORMAT,
        "mesh": str(mesh),
        "mesh_units": mesh_units,
        "arrays": f"{stem}.npz",
        "uv_from_mesh": c.UV is None,
        "landmarks": {k: int(v) for k, v in c.landmarks.items()},
        "jaw_axis": [[round(float(x), 6) for x in p] for p in c.jaw_axis],
        "muscles": [_muscle_card(m) for m in c.muscles],
    }
    write_yaml(card_path, card)


def save_model(model: GenericModel, card_path: str | Path) -> None:
    """Write ``model`` as a card ``card_path`` (YAML) + ``<stem>.ply`` + ``<stem>.npz`` beside it.

    The mesh is binary PLY (float32 positions), the arrays an uncompressed ``.npz`` with fixed
    zip timestamps: the same model gives byte-identical files.
    """
    card_path = Path(card_path)
    card_path.parent.mkdir(parents=True, exist_ok=True)
    write_ply(card_path.parent / f"{card_path.stem}.ply", model.V, model.F)
    write_card(card_path, f"{card_path.stem}.ply", CardContents(
        landmarks=model.landmarks, jaw_weights=model.jaw_weights, jaw_axis=model.jaw_axis, regions=model.regions,
        muscles=model.muscles, UV=model.UV, FUV=model.FUV))
