"""``workbench check-colmap RUN_DIR``: export a run's triangulation as a COLMAP model and cross-check it.

Reads the run's ``landmarks/`` and ``triangulate/`` stage folders and writes::

    RUN_DIR/colmap/sparse/0/{cameras,images,points3D,rigs,frames}.bin   our points, binary
    RUN_DIR/colmap/text/{...}.txt                                       the same model as text
    RUN_DIR/colmap/bundle_adjusted/{...}.bin                            pycolmap's refined points

Both written models are read back with pycolmap and compared field by field (camera
parameters, poses, keypoints, points, tracks: must be identical). Then pycolmap triangulates
the same observations on its own and refines them by bundle adjustment with every camera held
fixed; a table shows our points next to pycolmap's, with the distances. Exit code 1 when the
read-back differs or the bundle-adjusted points are farther than ``--tol`` mm from ours.

Open the model in the COLMAP GUI with File > Import model (``colmap/sparse/0``); image names
are the rig's capture image file names, so pointing COLMAP's image path at the rig's image
folder shows the photos.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.errors import InputError
from workbench.io.jsonfile import read_json
from workbench.io.yamlfile import read_yaml


@dataclass
class ColmapCheck:
    """What :func:`check_colmap` found (N landmarks)."""

    names: list[str]
    ours: np.ndarray  # (N, 3) mm
    colmap_tri: np.ndarray  # (N, 3) pycolmap's triangulation, mm
    colmap_ba: np.ndarray  # (N, 3) after pycolmap BA with fixed cameras, mm
    ours_rms_px: np.ndarray  # (N,) our reprojection RMS per point
    colmap_err_px: np.ndarray  # (N,) pycolmap's per-point reprojection error after BA (mean)
    views: list[list[str]]
    roundtrip: dict[str, dict[str, float]]  # "binary"/"text" -> compare_reconstructions
    folder: Path

    @property
    def max_diff_mm(self) -> float:
        return float(np.linalg.norm(self.colmap_ba - self.ours, axis=1).max())


def check_colmap(run_dir: str | Path) -> ColmapCheck:
    """Export, read back, re-triangulate and bundle-adjust a run's landmarks with pycolmap."""
    from workbench.core.colmap import read_model, write_model
    from workbench.reconstruct import colmap
    from workbench.stages import landmarks as landmarks_stage

    run_dir = Path(run_dir)
    for stage in ("landmarks", "triangulate"):
        if not (run_dir / stage).is_dir():
            raise InputError(run_dir, stage, f"the run has no finished {stage} stage (run a pipeline with it first)")
    lv = landmarks_stage.load(run_dir / "landmarks")
    doc = read_json(run_dir / "triangulate" / "points3d.json")
    pts = doc["points"]
    cams = [c.name for c in lv.cameras]
    col = {n: j for j, n in enumerate(lv.names)}
    N = len(lv.names)
    X = np.full((N, 3), np.nan)
    used = np.zeros((len(cams), N), dtype=bool)
    for name, p in pts.items():
        X[col[name]] = p["xyz"]
        for v in p["views"]:
            used[cams.index(v), col[name]] = True
    rec, ids = colmap.build_reconstruction(lv.cameras, lv.observed, used, X, _image_names(run_dir, cams))
    out = run_dir / "colmap"
    write_model(rec, out / "sparse" / "0", out / "text")
    roundtrip = {
        "binary": colmap.compare_reconstructions(rec, read_model(out / "sparse" / "0")),
        "text": colmap.compare_reconstructions(rec, read_model(out / "text")),
    }
    Xt = colmap.colmap_triangulate(lv.cameras, lv.observed, used)
    rec_ba, ids_ba = colmap.build_reconstruction(lv.cameras, lv.observed, used, Xt, _image_names(run_dir, cams))
    colmap.colmap_bundle_adjust(rec_ba)
    rec_ba.update_point_3d_errors()
    write_model(rec_ba, out / "bundle_adjusted", None)
    keep = np.flatnonzero(ids >= 0)
    ours_rms = np.array([_rms([pts[lv.names[n]]["residuals_px"][v] for v in pts[lv.names[n]]["views"]]) for n in keep])
    return ColmapCheck(
        names=[lv.names[n] for n in keep],
        ours=X[keep],
        colmap_tri=Xt[keep],
        colmap_ba=colmap.points_of(rec_ba, ids_ba[keep]),
        ours_rms_px=ours_rms,
        colmap_err_px=np.array([rec_ba.point3D(int(i)).error for i in ids_ba[keep]]),
        views=[[cams[v] for v in np.flatnonzero(used[:, n])] for n in keep],
        roundtrip=roundtrip,
        folder=out,
    )


def _rms(vectors: list[list[float]]) -> float:
    return float(np.sqrt(np.mean(np.sum(np.square(vectors), axis=1))))


def _image_names(run_dir: Path, cams: list[str]) -> list[str]:
    """The rig's capture image file names (``<camera>.png`` when the run's rig is unknown)."""
    names = [f"{c}.png" for c in cams]
    cfg = run_dir / "config.yaml"
    if not cfg.is_file():
        return names
    try:
        from workbench.rig.rigfile import load_rig  # as check_colmap: only when the command runs

        rig = load_rig(Path(read_yaml(cfg)["rig"]))
        return [Path(rig.entry(c).image).name if rig.entry(c).image else n for c, n in zip(cams, names)]
    except (InputError, KeyError, TypeError):
        return names


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "check-colmap",
        help="export the run's landmarks as a COLMAP model and cross-check them with pycolmap",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run folder with landmarks/ and triangulate/")
    p.add_argument("--tol", type=float, default=1e-4, help="largest accepted distance to pycolmap's BA points, mm")
    p.set_defaults(func=main)
    return p


def main(args: argparse.Namespace) -> int:
    # Imported when the command runs, like check_colmap's.
    from rich.console import Console
    from rich.table import Table

    res = check_colmap(args.run_dir)
    console = Console()
    t = Table(title=f"ours vs pycolmap ({len(res.names)} landmarks, cameras fixed)", show_edge=False, pad_edge=False)
    for h in ("landmark", "ours x, y, z mm", "pycolmap BA x, y, z mm", "|BA-ours| mm", "|tri-ours| mm",
              "ours rms px", "colmap err px", "views"):
        t.add_column(h, justify="left" if h == "landmark" else "right", no_wrap=True)
    d_ba = np.linalg.norm(res.colmap_ba - res.ours, axis=1)
    d_tri = np.linalg.norm(res.colmap_tri - res.ours, axis=1)
    for k, name in enumerate(res.names):
        t.add_row(name, _xyz(res.ours[k]), _xyz(res.colmap_ba[k]), f"{d_ba[k]:.2e}", f"{d_tri[k]:.2e}",
                  f"{res.ours_rms_px[k]:.3f}", f"{res.colmap_err_px[k]:.3f}", str(len(res.views[k])))
    console.print(t)
    ok_rt = all(v == 0.0 for d in res.roundtrip.values() for v in d.values())
    for kind, d in res.roundtrip.items():
        status = "[green]identical[/]" if all(v == 0.0 for v in d.values()) else f"[red]differs {d}[/]"
        console.print(f"COLMAP {kind} model read back: {status}")
    ok_ba = res.max_diff_mm <= args.tol
    colour = "green" if ok_ba else "red"
    console.print(f"largest |pycolmap BA - ours|: [{colour}]{res.max_diff_mm:.3e} mm[/] (tolerance {args.tol:g} mm); "
                  f"pycolmap's own triangulation before BA: {d_tri.max():.3e} mm")
    console.print(f"model written to {res.folder}/ (sparse/0 binary, text/, bundle_adjusted/)")
    return 0 if ok_rt and ok_ba else 1


def _xyz(x: np.ndarray) -> str:
    return ", ".join(f"{v:.3f}" for v in x)
