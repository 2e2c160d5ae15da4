"""``workbench check-colmap``: model export + read-back + pycolmap BA on a finished run folder."""

import numpy as np
import pytest
from tests.support.landmark_rig import write_rig_folder
from workbench.synth.three_views import head_points, three_cameras
from tests.support.stage_context import stage_context


from workbench.cli import main as cli_main  # noqa: E402
from workbench.commands.check_colmap import check_colmap  # noqa: E402
from workbench.landmarks.scheme import NAMES  # noqa: E402
from workbench.core.colmap import read_model  # noqa: E402
from workbench.rig.rigfile import load_rig  # noqa: E402
from workbench.stages import landmarks, triangulate  # noqa: E402


@pytest.fixture
def run_dir(tmp_path):
    cams = three_cameras()

    def edit(obs):
        obs[0, 3] = np.nan  # a two-view landmark
        obs[2, 50] += [15, 15]  # an outlier view (dropped by triangulate, kept as a bare keypoint)

    rig = load_rig(write_rig_folder(tmp_path / "rig", cams, head_points(len(NAMES)), list(NAMES), 0.5, edit=edit))
    run = tmp_path / "run"
    landmarks.run(stage_context(run / "landmarks", rig), landmarks.Config())
    triangulate.run(stage_context(run / "triangulate", rig, {"landmarks": run / "landmarks"}),
                    triangulate.Config(overlays=False, colmap_check=False))
    return run


def test_check_colmap_exports_and_agrees(run_dir):
    res = check_colmap(run_dir)
    assert all(v == 0.0 for d in res.roundtrip.values() for v in d.values())
    assert res.max_diff_mm < 1e-4
    np.testing.assert_allclose(res.colmap_err_px, res.ours_rms_px, rtol=0.5)  # mean vs rms of the same residuals
    rec = read_model(run_dir / "colmap" / "sparse" / "0")
    assert rec.num_points3D() == len(NAMES)
    assert rec.point3D(int(np.flatnonzero(np.array(res.names) == "50")[0] + 1)).track.length() == 2
    assert res.views[res.names.index("3")] == ["front", "left"]
    for f in ("cameras.txt", "images.txt", "points3D.txt"):
        assert (run_dir / "colmap" / "text" / f).is_file()


def test_cli_prints_table_and_exits_zero(run_dir, capsys):
    assert cli_main(["check-colmap", str(run_dir)]) == 0
    out = capsys.readouterr().out
    assert "pycolmap BA" in out and "identical" in out


def test_cli_without_a_triangulation_is_bad_input(tmp_path, capsys):
    assert cli_main(["check-colmap", str(tmp_path)]) == 2
    assert "landmarks" in capsys.readouterr().err
