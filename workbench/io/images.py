"""Images and masks on disk (PNG/JPEG via OpenCV), validated on read, deterministic on write.

Images in memory are RGB ``uint8`` arrays of shape (H, W, 3); masks are ``bool`` (H, W).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from workbench.errors import InputError, not_a_file


def read_image(path: str | Path, size: tuple[int, int] | None = None, field: str = "") -> np.ndarray:
    """Read an image as RGB uint8 (H, W, 3); grey images are expanded to 3 channels.

    Parameters
    ----------
    size : optional expected (width, height); a mismatch raises :class:`InputError`.
    field : the rig-file field that named this image, for error messages.
    """
    img = _decode(path, cv2.IMREAD_COLOR, field, size)
    img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    _check_size(img, path, size, field)
    return img


def read_gray(path: str | Path, size: tuple[int, int] | None = None, field: str = "") -> np.ndarray:
    """Read an image as grey uint8 (H, W)."""
    img = _decode(path, cv2.IMREAD_GRAYSCALE, field, size)
    _check_size(img, path, size, field)
    return img


def read_mask(path: str | Path, size: tuple[int, int] | None = None, field: str = "") -> np.ndarray:
    """Read a mask image as bool (H, W): True where the pixel value is >= 128."""
    return read_gray(path, size, field) >= 128


def as_uint8(img: np.ndarray, who: str = "as_uint8") -> np.ndarray:
    """A uint8 image as is, a bool mask as 0 / 255 uint8; any other dtype is a ValueError naming ``who``."""
    a = np.asarray(img)
    if a.dtype == bool:
        a = a.astype(np.uint8) * 255
    if a.dtype != np.uint8:
        raise ValueError(f"{who} expects uint8 or bool images, got {a.dtype}")
    return a


PNG_LEVEL = 4
"""zlib level of every PNG the workbench writes: fixed, so the bytes are stable; 4 writes a 2048^2
atlas in about 40 % of level 6's time for 8 % more bytes (measured on the sample run's texture)."""


def shrink(img: np.ndarray, max_px: int, nearest: bool = False) -> np.ndarray:
    """``img`` scaled down so that its longer side is at most ``max_px`` (aspect kept; area
    averaging, or ``nearest`` for label images whose values must survive); unchanged when it fits."""
    h, w = img.shape[:2]
    if max(h, w) <= max_px:
        return img
    s = max_px / max(h, w)
    size = (max(1, round(w * s)), max(1, round(h * s)))
    return cv2.resize(img, size, interpolation=cv2.INTER_NEAREST if nearest else cv2.INTER_AREA)


def encode_png(img: np.ndarray, who: str = "encode_png") -> bytes:
    """uint8 RGB (H, W, 3), RGBA, grey (H, W) or bool (H, W) as PNG bytes at :data:`PNG_LEVEL`
    (``who`` names the caller in the error for another dtype)."""
    a = as_uint8(img, who)
    if a.ndim == 3:
        a = cv2.cvtColor(a, cv2.COLOR_RGB2BGR if a.shape[2] == 3 else cv2.COLOR_RGBA2BGRA)
    ok, buf = cv2.imencode(".png", a, [cv2.IMWRITE_PNG_COMPRESSION, PNG_LEVEL])
    if not ok:
        raise ValueError("could not encode the image as PNG")
    return buf.tobytes()


def write_png(path: str | Path, img: np.ndarray) -> None:
    """Write uint8 RGB (H, W, 3), RGBA, grey (H, W) or bool (H, W) as PNG (:func:`encode_png`)."""
    Path(path).write_bytes(encode_png(img, "write_png"))


MAX_PIXELS = 1 << 28
"""The most pixels an image file may claim (268 M, about 800 MB decoded as RGB): far above any
camera's capture, low enough that a damaged or hostile header cannot exhaust the memory."""

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_header_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a PNG's IHDR chunk, or None when ``data`` does not start like a PNG.

    The header is read, not the pixels, so a file's claimed size can be checked before decoding
    (a decoder allocates what the header claims).
    """
    if len(data) < 24 or data[:8] != _PNG_SIGNATURE or data[12:16] != b"IHDR":
        return None
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


_JPEG_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}
"""JPEG start-of-frame markers (baseline, progressive, lossless, ...): they hold the image size."""


def jpeg_header_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a JPEG's start-of-frame segment, or None when ``data`` does not start
    like a JPEG or has no such segment before its first scan (the size is read, not the pixels)."""
    frame = _jpeg_frame(data)
    return None if frame is None else frame[:2]


def _jpeg_frame(data: bytes) -> tuple[int, int, int, int] | None:
    """(width, height, bits per sample, components) of a JPEG's start-of-frame segment (None: see
    :func:`jpeg_header_size`)."""
    if data[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 4 <= len(data) and data[i] == 0xFF:
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker == 0xDA:  # start of scan: no frame header came first
            return None
        length = int.from_bytes(data[i + 2:i + 4], "big")
        if marker in _JPEG_SOF:
            if i + 10 > len(data):
                return None
            return (int.from_bytes(data[i + 7:i + 9], "big"), int.from_bytes(data[i + 5:i + 7], "big"),
                    data[i + 4], data[i + 9])
        i += 2 + length
    return None


@dataclass(frozen=True)
class ImageHeader:
    """What an image file's header says, read without decoding the pixels (:func:`read_header`).

    Attributes
    ----------
    format : ``"PNG"`` or ``"JPEG"``.
    width, height : px.
    bit_depth : bits per sample (a palette PNG: 8, its palette's).
    colour : the pixels have colour channels (PNG colour types 2, 3, 6; a 3-component JPEG),
        not grey (PNG 0, 4; a 1-component JPEG).
    complete : the file ends as its format requires (PNG: the IEND chunk; JPEG: the EOI marker),
        so it was not cut short.
    """

    format: str
    width: int
    height: int
    bit_depth: int
    colour: bool
    complete: bool


_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def read_header(path: str | Path) -> ImageHeader | None:
    """The header of a PNG or JPEG file (its first 64 KiB and last bytes are read), or None
    when the file is neither (or its header is cut off)."""
    with open(path, "rb") as f:
        head = f.read(1 << 16)
        f.seek(max(0, f.seek(0, 2) - 64))
        tail = f.read()
    size = png_header_size(head)
    if size is not None and len(head) >= 26:
        depth, ctype = head[24], head[25]
        return ImageHeader("PNG", *size, 8 if ctype == 3 else depth, ctype in (2, 3, 6), _PNG_END in tail)
    frame = _jpeg_frame(head)
    if frame is not None:
        return ImageHeader("JPEG", frame[0], frame[1], frame[2], frame[3] >= 3, b"\xff\xd9" in tail[-32:])
    return None


def read_stored(path: str | Path, size: tuple[int, int] | None = None, field: str = "") -> np.ndarray:
    """An image's pixels as the file stores them: uint8 or uint16, (H, W) grey or (H, W, C) BGR(A)
    (the header's size is checked before decoding, as by :func:`read_image`)."""
    img = _decode(path, cv2.IMREAD_UNCHANGED, field, size)
    _check_size(img, path, size, field)
    return img


def _decode(path: str | Path, flag: int, field: str, size: tuple[int, int] | None = None) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        why = not_a_file(path).removesuffix(f": {path}")
        raise InputError(path, field, "image file not found" if why == "file not found" else why)
    data = np.fromfile(str(path), dtype=np.uint8)
    head = data[:1 << 16].tobytes()
    png = png_header_size(head)
    claimed = png or jpeg_header_size(head)
    # a JPEG's EXIF orientation may turn it on decoding: either way round may fit (the decoded size decides)
    fits = () if size is None else {tuple(size)} if png else {tuple(size), tuple(size)[::-1]}
    if claimed is not None and size is not None and claimed not in fits:
        raise InputError(path, field, f"image is {claimed[0]}x{claimed[1]}, the rig says {size[0]}x{size[1]} "
                                      "(from the file's header; not decoded)")
    if claimed is not None and claimed[0] * claimed[1] > MAX_PIXELS:
        raise InputError(path, field, f"the file's header says {claimed[0]}x{claimed[1]}, more than {MAX_PIXELS} pixels "
                                      "(not decoded)")
    if data.size == 0:
        raise InputError(path, field, "the image file is empty (0 bytes)")
    img = cv2.imdecode(data, flag)
    if img is None:
        raise InputError(path, field, "not a readable image (truncated or unknown format)")
    return img


def _check_size(img: np.ndarray, path: str | Path, size: tuple[int, int] | None, field: str) -> None:
    if size is not None and (img.shape[1], img.shape[0]) != tuple(size):
        raise InputError(path, field, f"image is {img.shape[1]}x{img.shape[0]}, the rig says {size[0]}x{size[1]}")
