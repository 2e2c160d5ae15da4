"""Compare regenerated data with the committed files by what holds on every machine.

The workbench makes its sample rig, generic head and landmark convention with its own code, and
one machine reproduces them byte for byte (tests/test_rel_resume_determinism.py checks two runs).
Another CPU need not: Embree, NumPy's SIMD kernels and OpenBLAS may round the last bit of a float
differently, and a value that lands on .5 before the rounding to uint8 flips by one grey level.
So a regenerated file is compared by kind, each with a tolerance that such a last-bit difference
stays far inside and any real change of the generator (a moved vertex, a shifted camera, another
texture) exceeds by orders of magnitude:

- text numbers (YAML, JSON): integers, strings and structure equal; floats within ``NUMBER_ABS``
  (1e-5 mm or px: the card rounds to 1e-6, so one rounding flip is 1e-6; a real change is >= 1e-3);
- images (PNG): same size and channels, every pixel within ``PIXEL_LEVELS`` (1 grey level) and at
  most ``PIXEL_FRACTION`` of the pixels different (0.1 %);
- binary PLY: the same element counts and integer data (faces, colours within one level), float
  data within ``PLY_ABS`` (1e-4 mm, float32 storage);
- NPZ arrays: integer arrays equal, float arrays within ``PLY_ABS``;
- anything else: byte-identical.

Measured: the sample rig regenerated with NumPy's AVX2 kernels disabled
(``NPY_DISABLE_CPU_FEATURES=X86_V3``) and OpenBLAS forced to another kernel
(``OPENBLAS_CORETYPE=Sandybridge``) differs from the committed one in every ground-truth YAML and
landmark JSON file, by at most 2.3e-13 mm or px, and in 79 of its 92 PNGs, by one grey level in at
most 0.0074 % of the pixels; on an AVX-512 machine, 7-80 pixels per 1024^2 image. The bounds
above hold these with a margin of 10^7 and 13, and a regenerated rig that is really different
(another seed, subject or camera) fails them everywhere.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import cv2
import numpy as np
import yaml

NUMBER_ABS = 1e-5
PIXEL_LEVELS = 1
PIXEL_FRACTION = 1e-3
PLY_ABS = 1e-4


def files(root: Path) -> list[Path]:
    """Relative paths of every file below ``root``, sorted."""
    return sorted(p.relative_to(root) for p in Path(root).rglob("*") if p.is_file())


def _numbers(a, b, where: str) -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            return [f"{where}: keys {list(a)[:5]}... != {list(b)[:5]}..."]
        return [m for k in a for m in _numbers(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} items != {len(b)}"]
        return [m for i, (x, y) in enumerate(zip(a, b)) for m in _numbers(x, y, f"{where}[{i}]")]
    if isinstance(a, float) or isinstance(b, float):
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool) and abs(a - b) <= NUMBER_ABS:
            return []
        return [f"{where}: {a!r} != {b!r} (tolerance {NUMBER_ABS:g})"]
    return [] if a == b and type(a) is type(b) else [f"{where}: {a!r} != {b!r}"]


def _image(a: Path, b: Path) -> list[str]:
    x, y = (cv2.imread(str(p), cv2.IMREAD_UNCHANGED) for p in (a, b))
    if x is None or y is None or x.shape != y.shape or x.dtype != y.dtype:
        return [f"image {None if x is None else x.shape} != {None if y is None else y.shape}"]
    d = np.abs(x.astype(np.int32) - y.astype(np.int32))
    d = d.max(axis=2) if d.ndim == 3 else d
    frac = float(np.count_nonzero(d)) / d.size
    if d.max() > PIXEL_LEVELS or frac > PIXEL_FRACTION:
        return [f"{np.count_nonzero(d)} pixels differ ({100 * frac:.4f} %, limit {100 * PIXEL_FRACTION:g} %), by up to {d.max()} levels (limit {PIXEL_LEVELS})"]
    return []


_PLY_TYPES = {"float": "<f4", "double": "<f8", "uchar": "u1", "int": "<i4", "uint": "<u4", "short": "<i2", "ushort": "<u2"}


def read_binary_ply(path: Path) -> dict[str, np.ndarray]:
    """The elements of a binary little-endian PLY as structured arrays (faces: fixed-size lists)."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    elements, body = [], io.BytesIO(data[end:])
    for line in data[:end].decode("ascii").splitlines():
        w = line.split()
        if w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property" and w[1] == "list":  # our writers always write triangles
            elements[-1][2].extend([("n", _PLY_TYPES[w[2]]), (w[4], _PLY_TYPES[w[3]], (3,))])
        elif w[0] == "property":
            elements[-1][2].append((w[2], _PLY_TYPES[w[1]]))
    out = {}
    for name, count, fields in elements:
        dt = np.dtype(fields)
        out[name] = np.frombuffer(body.read(dt.itemsize * count), dtype=dt, count=count)
    return out


def _arrays(x: dict[str, np.ndarray], y: dict[str, np.ndarray]) -> list[str]:
    if sorted(x) != sorted(y):
        return [f"arrays {sorted(x)} != {sorted(y)}"]
    bad = []
    for k in x:
        a, b = x[k], y[k]
        for f in a.dtype.names or (None,):
            u, v = (a, b) if f is None else (a[f], b[f])
            label = k if f is None else f"{k}.{f}"
            if u.shape != v.shape or u.dtype != v.dtype:
                bad.append(f"{label}: {u.dtype}{u.shape} != {v.dtype}{v.shape}")
            elif u.dtype.kind == "f":
                err = float(np.max(np.abs(u.astype(np.float64) - v))) if u.size else 0.0
                if not err <= PLY_ABS:
                    bad.append(f"{label}: differs by up to {err:g} (tolerance {PLY_ABS:g})")
            elif u.dtype == np.uint8 and label.endswith(("red", "green", "blue")):
                if u.size and np.max(np.abs(u.astype(int) - v)) > PIXEL_LEVELS:
                    bad.append(f"{label}: colours differ by more than {PIXEL_LEVELS} level")
            elif not np.array_equal(u, v):
                bad.append(f"{label}: {int(np.count_nonzero(u != v))} entries differ")
    return bad


def compare_file(new: Path, ref: Path) -> list[str]:
    """What differs between a regenerated file and the committed one beyond the stated tolerances."""
    suffix = ref.suffix.lower()
    if suffix == ".png":
        return _image(new, ref)
    if suffix in (".yaml", ".yml"):
        return _numbers(yaml.safe_load(new.read_text()), yaml.safe_load(ref.read_text()), "")
    if suffix == ".json":
        return _numbers(json.loads(new.read_text()), json.loads(ref.read_text()), "")
    if suffix == ".ply":
        return _arrays(read_binary_ply(new), read_binary_ply(ref))
    if suffix == ".npz":
        with np.load(new) as x, np.load(ref) as y:
            return _arrays(dict(x), dict(y))
    return [] if new.read_bytes() == ref.read_bytes() else ["bytes differ"]


def compare_trees(new: Path, ref: Path) -> list[str]:
    """Every difference beyond tolerance between two folders, as ``relative/path: what`` lines."""
    a, b = files(new), files(ref)
    if a != b:
        return [f"file lists differ: only new {sorted(set(a) - set(b))}, only committed {sorted(set(b) - set(a))}"]
    return [f"{rel}: {m}" for rel in b for m in compare_file(new / rel, ref / rel)]
