"""The landmark scheme: iBUG-68 (the order every 68-point detector uses) plus ear points.

Names are strings. The 68 iBUG points are named by their 0-based index, ``"0"`` .. ``"67"``
(0-16 jaw line from the subject's right to left, 17-26 brows, 27-35 nose, 36-47 eyes,
48-67 lips). Ear points are named ``ear_<side>_<part>`` with side ``r``/``l`` the
**subject's** right/left (iBUG's convention too: point 0 is on the subject's right).

Per-view landmark files are JSON objects ``{name: [x, y]}`` in pixels ((0, 0) = centre of
the top-left pixel); a point that is not marked is absent, never (0, 0).
"""

from __future__ import annotations

IBUG68 = tuple(str(i) for i in range(68))
EAR_PARTS = ("tragus", "helix_top", "lobule")
EARS = tuple(f"ear_{side}_{part}" for side in ("r", "l") for part in EAR_PARTS)
NAMES = IBUG68 + EARS
"""Every landmark name the workbench knows, in canonical order."""

GROUPS = {
    "jaw": IBUG68[0:17],
    "brows": IBUG68[17:27],
    "nose": IBUG68[27:36],
    "eyes": IBUG68[36:48],
    "lips": IBUG68[48:68],
    "ears": EARS,
}

# iBUG-68 left/right mirror pairs (subject's right <-> left), for symmetric models and checks.
_MIRROR_PAIRS = (
    [(i, 16 - i) for i in range(8)]
    + [(17 + i, 26 - i) for i in range(5)]
    + [(31, 35), (32, 34)]
    + [(36, 45), (37, 44), (38, 43), (39, 42), (40, 47), (41, 46)]
    + [(48, 54), (49, 53), (50, 52), (60, 64), (61, 63), (67, 65), (59, 55), (58, 56)]
)
MIRROR = {str(a): str(b) for a, b in _MIRROR_PAIRS} | {str(b): str(a) for a, b in _MIRROR_PAIRS}
MIRROR |= {f"ear_r_{p}": f"ear_l_{p}" for p in EAR_PARTS} | {f"ear_l_{p}": f"ear_r_{p}" for p in EAR_PARTS}
MIRROR |= {n: n for n in NAMES if n not in MIRROR}  # midline points map to themselves
