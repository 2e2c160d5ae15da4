"""Triangle meshes on disk: OBJ (with UVs and material) and binary PLY, read and written; GLB read.

Meshes in memory are libigl-style arrays: ``V`` (#V, 3) float64 in mm, ``F`` (#F, 3) int32.
Writers format numbers deterministically, so the same arrays give byte-identical files.
"""

from __future__ import annotations

import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.core.topology import in_order_of_appearance
from workbench.errors import InputError


def check_mesh(V: np.ndarray, F: np.ndarray, source: str | Path = "<mesh>") -> tuple[np.ndarray, np.ndarray]:
    """Validate and normalise dtypes: finite float64 vertices, int32 in-range triangle indices."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3 or len(V) == 0:
        raise InputError(source, "vertices", f"expected a (#V, 3) array with #V > 0, got shape {V.shape}")
    if F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
        raise InputError(source, "faces", f"expected a (#F, 3) triangle array with #F > 0, got shape {F.shape}")
    if not np.all(np.isfinite(V)):
        raise InputError(source, "vertices", "contain NaN or inf")
    if F.min() < 0 or F.max() >= len(V):
        raise InputError(source, "faces", f"vertex index out of range 0..{len(V) - 1} (min {F.min()}, max {F.max()})")
    return V, F.astype(np.int32)


def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read an OBJ or PLY triangle mesh (polygons are fan-triangulated).

    Returns
    -------
    V : (#V, 3) float64, F : (#F, 3) int32.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "", "mesh file not found")
    suffix = path.suffix.lower()
    if suffix == ".obj":
        V, F, _, _ = read_obj(path)
        return V, F
    if suffix == ".ply":
        m, chatter = _read_open3d_quietly(path)
        if len(m.vertices) == 0 or len(m.triangles) == 0 or chatter:
            why = f" ({chatter})" if chatter else ""
            raise InputError(path, "", f"not a readable triangle mesh: {len(m.vertices)} vertices, {len(m.triangles)} "
                                       f"faces read{why}; truncated, malformed, or a point cloud")
        return check_mesh(np.asarray(m.vertices), np.asarray(m.triangles), path)
    raise InputError(path, "", f"unsupported mesh format {suffix!r} (expected .obj or .ply)")


@dataclass(frozen=True)
class TexturedMesh:
    """A mesh as read from a file, in the file's units.

    Attributes
    ----------
    V : (#V, 3) float64.  F : (#F, 3) int32.
    UV : (#T, 2) float64 or None.  FUV : (#F, 3) int32 or None (OBJ-style UVs: v up).
    file_vertex : (#V_file,) int64, the vertex of ``V`` each vertex of the file became
        (the identity unless vertices were merged).
    """

    V: np.ndarray
    F: np.ndarray
    UV: np.ndarray | None
    FUV: np.ndarray | None
    file_vertex: np.ndarray


def read_textured_mesh(path: str | Path) -> TexturedMesh:
    """Read an OBJ, PLY or glTF binary (GLB) triangle mesh with its texture coordinates when it has them.

    OBJ goes through :func:`read_obj`; PLY and GLB through Open3D. A glTF file stores one vertex
    per UV-seam corner, so GLB vertices at exactly the same position are merged into one (the
    first in file order; :func:`weld`), and the texture coordinates stay per corner; OBJ and PLY
    vertices are kept as the file numbers them. UVs are OBJ-style (v up; Open3D turns glTF's
    top-left origin around).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".obj":
        V, F, UV, FUV = read_obj(path)
        return TexturedMesh(V, F, UV, FUV, np.arange(len(V)))
    if suffix not in (".ply", ".glb"):
        raise InputError(path, "", f"unsupported mesh format {suffix!r} (expected .obj, .ply or .glb)")
    if not path.is_file():
        raise InputError(path, "", "mesh file not found")
    m, chatter = _read_open3d_quietly(path)
    if len(m.vertices) == 0 or len(m.triangles) == 0:
        why = f" ({chatter})" if chatter else ""
        raise InputError(path, "", f"not a readable triangle mesh: {len(m.vertices)} vertices, {len(m.triangles)} "
                                   f"faces read{why}; truncated, malformed, or a point cloud")
    V, F = check_mesh(np.asarray(m.vertices), np.asarray(m.triangles), path)
    UV = FUV = None
    if m.has_triangle_uvs() and len(m.triangle_uvs) == 3 * len(F):
        corners = np.asarray(m.triangle_uvs, dtype=np.float64)  # Open3D gives glTF's UVs OBJ-style (v up)
        UV, inverse = np.unique(corners, axis=0, return_inverse=True)
        FUV = inverse.reshape(-1, 3).astype(np.int32)
    file_vertex = np.arange(len(V))
    if suffix == ".glb":
        keep, file_vertex = weld(V)
        V, F = V[keep], file_vertex[F].astype(np.int32)
    return TexturedMesh(V, F, UV, FUV, file_vertex)


def weld(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices at exactly the same position, keeping file order.

    Returns
    -------
    keep : (#V',) int64, the first vertex of each distinct position, in file order.
    new : (#V,) int64, the index into ``V[keep]`` of every vertex.
    """
    _, first, inverse = np.unique(np.asarray(V), axis=0, return_index=True, return_inverse=True)
    return np.sort(first).astype(np.int64), in_order_of_appearance(inverse)


def _read_open3d_quietly(path: Path):
    """Open3D's triangle-mesh reader (PLY, GLB) with its C-level stderr messages (RPly's) captured: (mesh, first message)."""
    import open3d as o3d  # Open3D (seconds to import) only for PLY: OBJ files and the writers do without it

    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as log:
        os.dup2(log.fileno(), 2)
        try:
            with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
                m = o3d.io.read_triangle_mesh(str(path))
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        log.seek(0)
        lines = log.read().decode("utf-8", "replace").strip().splitlines()
    return m, (lines[0].strip() if lines else "")


def read_obj(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Read an OBJ: positions, triangles, and texture coordinates if every face has them.

    Returns
    -------
    V : (#V, 3) float64, F : (#F, 3) int32, UV : (#T, 2) float64 or None, FUV : (#F, 3) int32 or None.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "", "mesh file not found")
    verts, uvs, faces, fuvs = [], [], [], []
    all_uv = True
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as e:
        raise InputError(path, "", f"cannot read ({e.strerror})") from None
    fast = _plain_triangles(text)
    if fast is not None:
        verts, uvs, faces, fuvs = fast
        all_uv = fuvs is not None
        fuvs = fuvs if all_uv else []
    for lineno, line in enumerate(() if fast is not None else text.splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        tag = parts[0]
        try:
            if tag == "v":
                verts.append([float(x) for x in parts[1:4]])
            elif tag == "vt":
                uvs.append([float(x) for x in parts[1:3]])
            elif tag == "f":
                idx = [p.split("/") for p in parts[1:]]
                vi = [_obj_index(p[0], len(verts)) for p in idx]
                ti = [_obj_index(p[1], len(uvs)) if len(p) > 1 and p[1] else -1 for p in idx]
                all_uv &= min(ti) >= 0
                for k in range(1, len(vi) - 1):
                    faces.append([vi[0], vi[k], vi[k + 1]])
                    fuvs.append([ti[0], ti[k], ti[k + 1]])
        except (ValueError, IndexError):
            raise InputError(path, f"line {lineno}", f"malformed {tag!r} record") from None
    V, F = check_mesh(np.array(verts, dtype=np.float64).reshape(-1, 3), np.array(faces, dtype=np.int64).reshape(-1, 3), path)
    if len(uvs) and all_uv and len(faces):
        UV = np.array(uvs, dtype=np.float64)
        FUV = np.array(fuvs, dtype=np.int32)
        if FUV.max() >= len(UV):
            raise InputError(path, "faces", "texture coordinate index out of range")
        return V, F, UV, FUV
    return V, F, None, None


def _plain_triangles(text: str):
    """(V, UV, F, FUV) arrays of an OBJ whose every record is ``v x y z``, ``vt u v`` and
    triangles ``f a b c`` or ``f a/ta b/tb c/tc`` (positive indices, single spaces: what writers of
    triangle meshes, this one included, write), parsed by NumPy in one pass; None for anything
    else (the general parser reads it). FUV is None without texture indices.
    """
    lines = text.splitlines()
    groups: dict[str, list[str]] = {"v ": [], "vt ": [], "f ": []}
    for line in lines:
        head = line[:3]
        key = "vt " if head == "vt " else head[:2]
        if key in groups:
            groups[key].append(line[len(key):])
        elif line[:1] in ("v", "f") or (line[:1].isspace() and line.strip()):
            return None  # vn, vp, an indented or tab-separated record: the general parser
    v, vt, f = (" ".join(groups[k]) for k in ("v ", "vt ", "f "))
    if "-" in f or "//" in f:
        return None
    try:
        V = np.array(v.split(), dtype=np.float64)
        UV = np.array(vt.split(), dtype=np.float64)
        slashes = f.count("/")
        n = len(groups["f "])
        if slashes not in (0, 3 * n):
            return None
        idx = np.array(f.replace("/", " ").split(), dtype=np.int64)
    except ValueError:
        return None
    per_face = 3 if slashes == 0 else 6
    if V.size != 3 * len(groups["v "]) or UV.size != 2 * len(groups["vt "]) or idx.size != per_face * n:
        return None
    idx = idx.reshape(n, per_face) - 1
    F, FUV = (idx, None) if slashes == 0 else (idx[:, 0::2], idx[:, 1::2])
    return V.reshape(-1, 3), UV.reshape(-1, 2), F, FUV


def _obj_index(s: str, n: int) -> int:
    i = int(s)
    return i - 1 if i > 0 else n + i


def write_obj(
    path: str | Path,
    V: np.ndarray,
    F: np.ndarray,
    UV: np.ndarray | None = None,
    FUV: np.ndarray | None = None,
    material: str | None = None,
    mtllib: str | None = None,
) -> None:
    """Write a triangle mesh as OBJ (1-based indices, ``v/vt`` when UVs are given).

    Parameters
    ----------
    V : (#V, 3), F : (#F, 3), UV : (#T, 2) in [0, 1] (v up, OBJ's convention), FUV : (#F, 3).
    material, mtllib : optional ``usemtl`` name and ``mtllib`` file name.
    """
    lines = ["# written by the Face Rig Workbench"]
    if mtllib:
        lines.append(f"mtllib {mtllib}")
    # Rows as Python numbers (tolist): %-formatting them is the f-string's "{:.9g}", without NumPy scalars.
    lines += ["v %.9g %.9g %.9g" % (x, y, z) for x, y, z in np.asarray(V, dtype=np.float64).tolist()]
    F1 = (np.asarray(F, dtype=np.int64) + 1).tolist()
    if UV is not None:
        lines += ["vt %.9g %.9g" % (u, v) for u, v in np.asarray(UV, dtype=np.float64).tolist()]
    if material:
        lines.append(f"usemtl {material}")
    if UV is not None:
        T1 = (np.asarray(FUV if FUV is not None else F, dtype=np.int64) + 1).tolist()
        lines += ["f %d/%d %d/%d %d/%d" % (a, ta, b, tb, c, tc) for (a, b, c), (ta, tb, tc) in zip(F1, T1)]
    else:
        lines += ["f %d %d %d" % (a, b, c) for a, b, c in F1]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def write_mtl(path: str | Path, material: str, texture: str) -> None:
    """Write a one-material MTL file whose diffuse map is ``texture`` (a path relative to the MTL)."""
    Path(path).write_text(
        f"newmtl {material}\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nNs 1\nillum 1\nmap_Kd {texture}\n", encoding="utf-8"
    )


def write_ply(path: str | Path, V: np.ndarray, F: np.ndarray, colors: np.ndarray | None = None) -> None:
    """Write a binary little-endian PLY (float32 positions, optional uint8 RGB, int32 triangles)."""
    V = np.asarray(V, dtype="<f4")
    F = np.asarray(F, dtype="<i4")
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(V)}",
              "property float x", "property float y", "property float z"]
    fields = [("xyz", "<f4", (3,))]
    if colors is not None:
        header += ["property uchar red", "property uchar green", "property uchar blue"]
        fields.append(("rgb", "u1", (3,)))
    header += [f"element face {len(F)}", "property list uchar int vertex_indices", "end_header"]
    vert = np.empty(len(V), dtype=fields)
    vert["xyz"] = V
    if colors is not None:
        vert["rgb"] = np.asarray(colors, dtype=np.uint8)
    face = np.empty(len(F), dtype=[("n", "u1"), ("idx", "<i4", (3,))])
    face["n"], face["idx"] = 3, F
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(vert.tobytes())
        f.write(face.tobytes())
