"""glTF 2.0 binary (.glb) writer: a textured head with expression morph targets and an animation.

One mesh, one primitive, one material (the baked texture as ``baseColorTexture``, unlit
look: metallic 0, roughness 1), morph targets (POSITION deltas, named in
``mesh.extras.targetNames``, the convention Blender and three.js read) and optionally one
animation that keys the morph weights over time (LINEAR interpolation).

glTF stores one UV per vertex, while an atlas has seams (a mesh vertex with several UVs), so
vertices are split per distinct (vertex, UV) corner pair; morph deltas follow the split.
glTF's UV origin is the top-left of the image: ``v_gltf = 1 - v`` for our OBJ-style UVs.

Reference: The Khronos Group, glTF 2.0 Specification (2021).
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.core.mesh import vertex_normals

_FLOAT, _UINT = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963


def split_seams(F: np.ndarray, FUV: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split vertices so every output vertex has one position and one UV.

    Parameters
    ----------
    F : (#F, 3) int position indices, FUV : (#F, 3) int UV indices.

    Returns
    -------
    vi : (#W,) source position index of each output vertex.
    ti : (#W,) source UV index of each output vertex.
    G : (#F, 3) int32 triangles over the output vertices.
    """
    pairs = np.stack([np.asarray(F).ravel(), np.asarray(FUV).ravel()], axis=1).astype(np.int64)
    uniq, inverse = np.unique(pairs, axis=0, return_inverse=True)
    return uniq[:, 0], uniq[:, 1], inverse.reshape(-1, 3).astype(np.int32)


@dataclass(frozen=True)
class GlbMesh:
    """What :func:`write_glb` writes.

    Attributes
    ----------
    V : (#V, 3) positions in mm, F : (#F, 3) triangles.
    UV : (#T, 2) in [0, 1] (v up), FUV : (#F, 3); both or neither.
    texture_png : PNG bytes of the base-colour texture (needs UVs).
    morph_targets : name -> (#V, 3) target POSITIONS (absolute, mm); stored as deltas from V.
    animation : (times (K,) seconds ascending, weights (K, #targets)) keyframes.
    rotation : (times (K,) seconds ascending, quaternions (K, 4) x, y, z, w) keyframes of the node's
        rotation (a head turn), in the same animation.
    """

    V: np.ndarray
    F: np.ndarray
    UV: np.ndarray | None = None
    FUV: np.ndarray | None = None
    texture_png: bytes | None = None
    morph_targets: dict[str, np.ndarray] | None = None
    animation: tuple[np.ndarray, np.ndarray] | None = None
    rotation: tuple[np.ndarray, np.ndarray] | None = None


class _Buffer:
    """The binary chunk being built, with its buffer views and accessors."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, data: bytes, target: int | None) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.blob.extend(data)
        self.views.append(view)
        return len(self.views) - 1

    def accessor(self, arr: np.ndarray, kind: str, ctype: int, target: int | None, minmax: bool = False) -> int:
        data = np.ascontiguousarray(arr, dtype="<f4" if ctype == _FLOAT else "<u4")
        acc = {"bufferView": self.view(data.tobytes(), target), "componentType": ctype,
               "count": int(len(data)), "type": kind}
        if minmax:
            flat = data.reshape(len(data), -1)
            acc["min"] = [float(x) for x in flat.min(axis=0)]
            acc["max"] = [float(x) for x in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def write_glb(path: str | Path, mesh: GlbMesh, name: str = "head", scale: float = 0.001) -> None:
    """Write ``mesh`` as a .glb file.

    Parameters
    ----------
    path : the file written. mesh : :class:`GlbMesh`. name : the node's and mesh's name.
    scale : node scale (glTF's unit is the metre: 0.001 turns mm into m).
    """
    V = np.asarray(mesh.V, dtype=np.float64)
    F = np.asarray(mesh.F, dtype=np.int64)
    if mesh.UV is not None:
        vi, ti, G = split_seams(F, mesh.FUV if mesh.FUV is not None else F)
        uv = np.asarray(mesh.UV, dtype=np.float64)[ti]
        uv = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])
    else:
        vi, G, uv = np.arange(len(V)), F.astype(np.int32), None
    P = V[vi]
    targets = list((mesh.morph_targets or {}).items())
    buf = _Buffer()
    attributes = {"POSITION": buf.accessor(P, "VEC3", _FLOAT, _ARRAY_BUFFER, minmax=True),
                  "NORMAL": buf.accessor(vertex_normals(P, G), "VEC3", _FLOAT, _ARRAY_BUFFER)}
    if uv is not None:
        attributes["TEXCOORD_0"] = buf.accessor(uv, "VEC2", _FLOAT, _ARRAY_BUFFER)
    primitive: dict = {"attributes": attributes, "indices": buf.accessor(G.ravel(), "SCALAR", _UINT, _ELEMENT_ARRAY_BUFFER, minmax=True), "mode": 4}
    if targets:
        primitive["targets"] = [
            {"POSITION": buf.accessor(np.asarray(T, dtype=np.float64)[vi] - P, "VEC3", _FLOAT, _ARRAY_BUFFER, minmax=True)}
            for _, T in targets
        ]
    gmesh: dict = {"name": name, "primitives": [primitive]}
    if targets:
        gmesh["weights"] = [0.0] * len(targets)
        gmesh["extras"] = {"targetNames": [n for n, _ in targets]}
    doc: dict = {
        "asset": {"version": "2.0", "generator": "Face Rig Workbench"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": name, "mesh": 0, "scale": [scale] * 3}],
        "meshes": [gmesh],
    }
    if mesh.texture_png is not None:
        if uv is None:
            raise ValueError("a texture needs UVs")
        _add_texture(doc, primitive, buf, mesh.texture_png)
    if (mesh.animation is not None and targets) or mesh.rotation is not None:
        _add_animation(doc, buf, mesh.animation if targets else None, len(targets), mesh.rotation)
    _pack(path, doc, buf)


def _add_texture(doc: dict, primitive: dict, buf: _Buffer, png: bytes) -> None:
    """The PNG as the base-colour texture of one unlit-looking material (metallic 0, roughness 1)."""
    doc["images"] = [{"bufferView": buf.view(bytes(png), None), "mimeType": "image/png"}]
    doc["samplers"] = [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071}]
    doc["textures"] = [{"sampler": 0, "source": 0}]
    doc["materials"] = [{"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                         "metallicFactor": 0.0, "roughnessFactor": 1.0}}]
    primitive["material"] = 0


def _add_animation(doc: dict, buf: _Buffer, animation: tuple[np.ndarray, np.ndarray] | None, n_targets: int,
                   rotation: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """One animation keying node 0: its morph weights and/or its rotation (LINEAR interpolation;
    glTF interpolates rotations LINEAR as a spherical blend)."""
    samplers, channels = [], []
    if animation is not None:
        times, weights = np.asarray(animation[0], dtype=np.float64), np.asarray(animation[1], dtype=np.float64)
        if weights.shape != (len(times), n_targets):
            raise ValueError(f"animation weights must be (#keys, #targets) = ({len(times)}, {n_targets})")
        samplers.append({"input": buf.accessor(times, "SCALAR", _FLOAT, None, minmax=True),
                         "output": buf.accessor(weights.ravel(), "SCALAR", _FLOAT, None), "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": 0, "path": "weights"}})
    if rotation is not None:
        times, q = np.asarray(rotation[0], dtype=np.float64), np.asarray(rotation[1], dtype=np.float64)
        if q.shape != (len(times), 4):
            raise ValueError(f"rotation keys must be (#keys, 4) quaternions, got {q.shape}")
        samplers.append({"input": buf.accessor(times, "SCALAR", _FLOAT, None, minmax=True),
                         "output": buf.accessor(q / np.linalg.norm(q, axis=1, keepdims=True), "VEC4", _FLOAT, None),
                         "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": 0, "path": "rotation"}})
    doc["animations"] = [{"name": "expressions", "samplers": samplers, "channels": channels}]


def _pack(path: str | Path, doc: dict, buf: _Buffer) -> None:
    """Write the GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded)."""
    while len(buf.blob) % 4:
        buf.blob.append(0)
    doc["buffers"] = [{"byteLength": len(buf.blob)}]
    doc["bufferViews"], doc["accessors"] = buf.views, buf.accessors
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + 8 + len(buf.blob)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(js), 0x4E4F534A) + js)
        f.write(struct.pack("<II", len(buf.blob), 0x004E4942) + bytes(buf.blob))


def read_glb_json(path: str | Path) -> dict:
    """The JSON chunk of a .glb file (for tests and tools)."""
    data = Path(path).read_bytes()
    magic, version, total = struct.unpack_from("<III", data, 0)
    if magic != 0x46546C67 or version != 2 or total != len(data):
        raise ValueError(f"{path}: not a glTF 2.0 binary file")
    n, kind = struct.unpack_from("<II", data, 12)
    return json.loads(data[20 : 20 + n])
