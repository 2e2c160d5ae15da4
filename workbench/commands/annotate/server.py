"""The annotation page's web server (Flask): the page and its assets, the images, and a small JSON API.

Every asset is package data (``static/``: one HTML page, one script, one style sheet; no build
step, nothing from the network). The API is stateless over the marks: the page sends the marks
it holds, so the server never has to mirror unsaved edits.

    GET  /                 the page
    GET  /api/state        the views: size, image URL, pre-filled points and their source, calibrated or not
    GET  /image/<camera>   the view's capture image, as stored (a mesh's view: its rendering, PNG)
    GET  /chart.svg        the landmark chart of the generic head (one element per name)
    POST /api/triangulate  {marks: {camera: {name: [x, y]}}} -> {errors: {camera: {name: px}}, message}
    POST /api/epipolar     {target, marks: {camera: [x, y]}} -> {curves: {camera: [[x, y], ...]}}
    POST /api/save         {marks: {camera: {name: [x, y] | null}}} -> {written, unchanged, notes} or 400 {error}
                           (a rig: its landmark files; a mesh: the surface points' file)
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import quote

import numpy as np
from flask import Flask, Response, abort, jsonify, request, send_file

from workbench.commands.annotate.geometry import epipolar_curve, reprojection_errors
from workbench.commands.annotate.session import Session, save_marks
from workbench.errors import InputError
from workbench.landmarks.scheme import GROUPS, NAMES

STATIC = Path(__file__).resolve().parent / "static"


def create_app(session: Session) -> Flask:
    """The Flask application serving ``session``."""
    app = Flask(__name__, static_folder=str(STATIC), static_url_path="/static")
    app.json.sort_keys = False

    @app.before_request
    def same_origin_only():
        # A page of another site open in the same browser must not post marks here: a cross-site
        # JSON POST needs a CORS preflight this server never grants, and an Origin that is not this
        # server's own is refused outright.
        origin = request.headers.get("Origin")
        if origin is not None and origin.rstrip("/") != request.host_url.rstrip("/"):
            abort(403)

    @app.get("/")
    def page():
        return send_file(STATIC / "annotate.html", mimetype="text/html", max_age=0)

    @app.get("/api/state")
    def state():
        return jsonify(state_document(session))

    @app.get("/image/<camera>")
    def image(camera: str):
        view = _view_or_404(session, camera)
        if view.png is not None:
            return Response(view.png, mimetype="image/png")
        if view.image is None or not view.image.is_file():
            abort(404)
        return send_file(view.image, max_age=0)

    @app.get("/chart.svg")
    def chart():
        from workbench.commands.annotate.chart import generic_chart_svg

        return Response(generic_chart_svg(), mimetype="image/svg+xml")

    @app.post("/api/triangulate")
    def retriangulate():
        return jsonify(triangulate_document(session, _body().get("marks", {})))

    @app.post("/api/epipolar")
    def epipolar():
        body = _body()
        return jsonify(epipolar_document(session, str(body.get("target", "")), body.get("marks", {})))

    @app.post("/api/save")
    def save():
        try:
            marks = _body().get("marks")
            if session.mesh is None:
                result = save_marks(session, marks)
            else:
                from workbench.commands.annotate.mesh_points import save_surface_points

                result = save_surface_points(session, marks)
        except InputError as e:
            return jsonify({"error": str(e)}), 400
        except OSError as e:  # the disk, not the marks: the files not yet replaced keep their old content
            return jsonify({"error": f"{e.filename or 'landmark file'}: cannot write ({e.strerror or e})"}), 500
        return jsonify({"written": result.written, "unchanged": result.unchanged, "notes": result.notes})

    return app


def _body() -> dict:
    body = request.get_json(silent=True)
    if not isinstance(body, dict):
        abort(Response('{"error": "expected a JSON object"}', 400, mimetype="application/json"))
    return body


def _view_or_404(session: Session, camera: str):
    try:
        return session.view(camera)
    except InputError:
        abort(404)


def state_document(session: Session) -> dict:
    """The page's start: landmark names and groups, every view, calibration, startup notes."""
    return {
        "rig": str(session.path),
        "names": list(NAMES),
        "groups": {g: list(n) for g, n in GROUPS.items()},
        "calibrated": session.calibrated,
        "notes": session.notes,
        "views": [{"name": v.name, "width": v.width, "height": v.height,
                   "image": f"image/{quote(v.name)}" if v.png is not None or (v.image is not None and v.image.is_file()) else None,
                   "source": v.source, "file": str(v.landmarks_path), "declared": v.declared,
                   "points": v.points} for v in session.views],
    }


def _marks_array(session: Session, marks: dict) -> np.ndarray:
    """(V, N, 2) px of ``marks`` {camera: {name: [x, y]}} over the session's views and :data:`NAMES`, NaN = none."""
    obs = np.full((len(session.views), len(NAMES), 2), np.nan)
    index = {n: i for i, n in enumerate(NAMES)}
    for v, view in enumerate(session.views):
        for name, xy in (marks.get(view.name) or {}).items() if isinstance(marks, dict) else ():
            p = _point(xy)
            if name in index and p is not None:
                obs[v, index[name]] = p
    return obs


def _point(xy) -> np.ndarray | None:
    """(2,) float64 of a JSON ``[x, y]`` of two finite numbers, else None."""
    if not isinstance(xy, (list, tuple)) or len(xy) != 2 or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in xy):
        return None
    p = np.array(xy, dtype=np.float64)
    return p if np.all(np.isfinite(p)) else None


def triangulate_document(session: Session, marks: dict) -> dict:
    """Per-view, per-point reprojection errors (px) of the marks after a re-triangulation."""
    if not session.calibrated:
        return {"errors": {}, "message": "not calibrated: give --run RUN_DIR (or prior K, R, t in rig.yaml)"}
    errors, message = reprojection_errors([v.camera for v in session.views], _marks_array(session, marks), list(NAMES))
    out = {view.name: {n: float(errors[v, i]) for i, n in enumerate(NAMES) if np.isfinite(errors[v, i])}
           for v, view in enumerate(session.views)}
    return {"errors": out, "message": message}


def epipolar_document(session: Session, target: str, marks: dict) -> dict:
    """The epipolar curves in view ``target`` of one point marked in the other views ``{camera: [x, y]}``."""
    if not session.calibrated:
        return {"curves": {}}
    dst = _view_or_404(session, target).camera
    curves = {}
    for cam, xy in (marks.items() if isinstance(marks, dict) else ()):
        p = _point(xy)
        if cam == target or p is None:
            continue
        try:
            src = session.view(cam).camera
        except InputError:
            continue
        curves[cam] = np.round(epipolar_curve(src, p, dst), 3).tolist()
    return {"curves": curves}
