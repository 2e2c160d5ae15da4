"""``workbench synth --preview``: a contact sheet of heads (front, 3/4, side) and the rig's images."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.core.camera import Camera
from workbench.io.images import read_image, write_png
from workbench.render.raycast import Scene
from workbench.render.sheet import contact_sheet
from workbench.render.views import look_at
from workbench.rig.rigfile import load_rig
from workbench.synth.rig import HEAD_BACKGROUND, head_target
from workbench.synth.subject import Subject, built_subject, generic_subject

VIEWS = (("front", 0.0), ("3/4", 40.0), ("side", 90.0))


def turntable(subject: Subject, size: int = 512, distance_mm: float = 1000.0) -> list[tuple[str, np.ndarray]]:
    """Front, three-quarter (40 degrees) and side views of a subject (pinhole, toward its left)."""
    target = head_target(subject)
    f = 2.4 * size
    K = np.array([[f, 0, (size - 1) / 2], [0, f, (size - 1) / 2], [0, 0, 1.0]])
    scene = Scene([subject.surface()])
    out = []
    for label, yaw in VIEWS:
        a = np.radians(yaw)
        R, t = look_at(target + distance_mm * np.array([np.sin(a), 0.0, np.cos(a)]), target)
        r = scene.render(Camera(label, size, size, K, R, t), supersample=2, background=HEAD_BACKGROUND)
        out.append((f"{subject.name} {label}", r.rgb))
    return out


def write_preview(rig_dir: str | Path, subject: Subject, others: list[Subject] | None = None) -> Path:
    """Write ``rig_dir/preview.png``: the generic head, the rig's subject and one more built subject
    (front, 3/4, side), then every camera image of the rig.

    Parameters
    ----------
    others : the heads to show besides ``subject`` (default: the generic head and built subject
        ``skin.seed + 1``).
    """
    rig_dir = Path(rig_dir)
    heads = [generic_subject(), subject, built_subject(subject.skin.seed + 1)] if others is None else [subject, *others]
    tiles = [t for h in heads for t in turntable(h)]
    rig = load_rig(rig_dir / "rig.yaml")
    tiles += [(f"rig: {c.name}", read_image(rig.resolve(c.image))) for c in rig.doc.cameras]
    path = rig_dir / "preview.png"
    write_png(path, contact_sheet([t[1] for t in tiles], [t[0] for t in tiles], cols=3, tile=400))
    return path
