"""Any artist-made head with a card works (ICT-FaceKit), and the shipped head passes the
anthropometric check against the ICT-FaceKit heads (similarity + RBF from 68 landmarks)."""

from __future__ import annotations

import numpy as np
import pytest
from tests.support.paths import ASSETS

from workbench.generic.anthropometry import inner_face_distances
from workbench.generic.model import CardContents, LinearMuscle, load_model, write_card
from workbench.generic.rigging import estimate_jaw_axis, jaw_weights, place_muscles
from workbench.io.mesh import read_obj
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

ICT = ASSETS / "ict_facekit"
pytestmark = pytest.mark.skipif(not (ICT / "generic_neutral_mesh.obj").is_file(),
                                reason=f"third-party asset {ICT} is absent (../shared/assets is not beside this clone)")

# Multi-PIE 68-point vertex indices of the ICT-FaceKit topology (its README, quoted in SOURCE.md).
ICT_68 = list(ICT_FACEKIT_IBUG68)
SKIN = 14062  # vertices 0..14061: the one connected skin shell (face, scalp, ears, neck, sockets)


@pytest.fixture(scope="module")
def ict_card(tmp_path_factory):
    mesh = ICT / "generic_neutral_mesh.obj"
    V, F, _, _ = read_obj(mesh)
    V = V * 10.0  # cm -> mm
    L = {str(i): V[k] for i, k in enumerate(ICT_68)}
    axis = estimate_jaw_axis(L)
    w = jaw_weights(V, L, axis)
    w[SKIN:] = 0.0
    w[17039:21451] = 0.0  # teeth: upper and lower mixed in one range; left rigid here
    regions = {"face": np.arange(0, 9409), "skull": np.arange(9409, 11248), "mouth_cavity": np.arange(11248, 13294),
               "eye_sockets": np.arange(13294, 14062), "eyeballs": np.arange(21451, 24591)}
    centre = V[:SKIN].mean(axis=0)
    card = tmp_path_factory.mktemp("ict") / "ict_generic.yaml"
    write_card(card, mesh.resolve(), CardContents(landmarks={str(i): k for i, k in enumerate(ICT_68)},
               jaw_weights=w, jaw_axis=axis, regions=regions, muscles=place_muscles(L, centre)), mesh_units="cm")
    return card


def test_ict_card_loads(ict_card):
    m = load_model(ict_card)
    assert m.V.shape == (26719, 3) and len(m.F) > 26384       # quads fan-triangulated
    assert 240 < np.ptp(m.V[:SKIN, 0]) < 260                  # millimetres
    assert m.UV.shape[1] == 2 and m.FUV.shape == m.F.shape     # the OBJ's own UVs
    assert len(m.landmarks) == 68 and m.landmarks["30"] == 4857
    assert m.jaw_weights[m.landmarks["8"]] == 1.0 and m.jaw_weights[m.landmarks["30"]] == 0.0
    assert m.jaw_weights[m.landmarks["57"]] == 1.0 and m.jaw_weights[m.landmarks["51"]] == 0.0
    names = [x.name for x in m.muscles]
    assert len(names) == 29 and "zygomatic_major_l" in names and "buccinator_r" in names and "orbicularis_oris" in names and "platysma_r" in names
    zl = m.muscle("zygomatic_major_l")
    assert isinstance(zl, LinearMuscle) and zl.insertion[0] > 0 and zl.attachment[1] > zl.insertion[1]
    moved = m.warp(lambda P: P + [1.0, 2.0, 3.0])
    np.testing.assert_allclose(moved.jaw_axis - m.jaw_axis, [[1, 2, 3], [1, 2, 3]])


def _heads():
    yield "generic_neutral_mesh", ICT / "generic_neutral_mesh.obj"
    for p in sorted((ICT / "identities").glob("ict_identity_seed*.obj")):
        yield p.stem, p


@pytest.mark.parametrize("name, path", list(_heads()), ids=[n for n, _ in _heads()])
def test_anthropometric_check(generic_model, name, path):
    V, F, _, _ = read_obj(path)
    V = V * 10.0
    skin_F = F[np.all(F < SKIN, axis=1)]
    d = inner_face_distances(generic_model, V, skin_F, V[ICT_68])
    med, p95 = float(np.median(d)), float(np.percentile(d, 95))
    print(f"{name}: inner-face distance median {med:.2f} mm, p95 {p95:.2f} mm over {len(d)} vertices")
    assert len(d) > 5000
    assert med <= 1.5 and p95 <= 5.0, f"{name}: median {med:.2f} mm, p95 {p95:.2f} mm"
