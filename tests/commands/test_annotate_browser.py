"""The annotation page in real headless Chromium (Playwright): drag a point, save, the landmark file holds it.

The server runs in a thread on a free port; the page is driven with the mouse as a user would.
Checked: the dropped (or clicked) point is in the file within 0.5 px of where the mouse put it (image pixels),
the browser logged no console error, and the same holds with a 4000x3000 photo.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import pytest

from tests.stages.test_report import chromium
from tests.support.annotate_rig import annotate_rig, annotate_run
from workbench.landmarks.io import read_landmarks


def sync_playwright():
    """Playwright's driver: a dev dependency, so its absence is a broken setup, not a skip."""
    from playwright.sync_api import sync_playwright
    return sync_playwright


def serving(rig, run=None):
    from workbench.commands.annotate.session import open_session

    return serving_session(open_session(rig, run, detect=False))


@contextmanager
def serving_session(session):
    from werkzeug.serving import make_server

    from workbench.commands.annotate.server import create_app

    server = make_server("127.0.0.1", 0, create_app(session), threaded=True)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_port}/"
    finally:
        server.shutdown()
        server.server_close()


@contextmanager
def page_at(url):
    exe = chromium()
    with sync_playwright()() as p:
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            errors = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url)
            page.wait_for_selector("body[data-ready='1']", timeout=30000)
            yield page, errors
        finally:
            browser.close()


def save(page):
    """Ctrl+S, then wait for the page to say it saved."""
    page.evaluate("document.getElementById('status').textContent = ''")
    page.keyboard.press("Control+s")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('saved')", timeout=10000)


def drag_and_save(page, camera: str, name: str, by=(40, -25)) -> list[float]:
    """Drag ``name`` in view ``camera`` by ``by`` screen px, press Ctrl+S; returns where the drag
    put the point, image px (its old position plus the mouse's travel in image pixels)."""
    page.evaluate(f"annotate.selectView({camera!r})")
    old = page.evaluate(f"annotate.marks()[{camera!r}][{name!r}]")
    x, y = page.evaluate(f"annotate.toScreen({old[0]}, {old[1]})")
    x0, y0 = round(x), round(y)
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x0 + by[0] / 2, y0 + by[1] / 2, steps=4)
    page.mouse.move(x0 + by[0], y0 + by[1], steps=4)
    page.mouse.up()
    a = page.evaluate(f"annotate.toImage({x0}, {y0})")
    b = page.evaluate(f"annotate.toImage({x0 + by[0]}, {y0 + by[1]})")
    save(page)
    return [old[0] + b[0] - a[0], old[1] + b[1] - a[1]]


@pytest.mark.slow
def test_drag_a_point_and_save_in_chromium(tmp_path):
    rig, run = annotate_rig(tmp_path), annotate_run(tmp_path)
    with serving(rig, run) as url, page_at(url) as (page, errors):
        page.keyboard.press("n")  # select by keyboard: "0" -> "1"
        assert page.evaluate("annotate.state().point") == "1"
        page.evaluate("annotate.selectPoint('30')")  # the first view is 'right': curves from the other two
        page.wait_for_function("Object.keys(annotate.curves()).sort().join() === 'center,left'")
        page.evaluate("annotate.selectView('left')")
        page.wait_for_function("Object.keys(annotate.curves()).sort().join() === 'center,right'")
        want = drag_and_save(page, "left", "30")
        assert page.evaluate("annotate.errors()['left']['30']") > 5  # re-triangulated after the drag: the moved mark stands out
        assert page.locator("#chart circle.lm.current").get_attribute("data-name") == "30"
        assert not errors, errors
    got = read_landmarks(rig / "landmarks" / "left.json")["30"]
    assert abs(got[0] - want[0]) < 0.5 and abs(got[1] - want[1]) < 0.5, (got, want)


@pytest.mark.slow
def test_mark_unseen_and_place_by_click_in_chromium(tmp_path):
    """Delete removes the current point (absent from the file, never (0, 0)); a click places an unset one."""
    rig = annotate_rig(tmp_path)
    with serving(rig) as url, page_at(url) as (page, errors):
        page.evaluate("annotate.selectView('center')")
        page.evaluate("annotate.selectPoint('31')")
        page.keyboard.press("Delete")
        assert "31" not in page.evaluate("annotate.marks()['center']")
        assert page.locator("#points span[data-name='31']").get_attribute("class").split()[0] == "unset"
        save(page)
        assert "31" not in read_landmarks(rig / "landmarks" / "center.json")
        x, y = page.evaluate("annotate.toScreen(600.0, 420.0)")
        page.mouse.click(round(x), round(y))
        want = page.evaluate(f"annotate.toImage({round(x)}, {round(y)})")
        save(page)
        assert not errors, errors
    got = read_landmarks(rig / "landmarks" / "center.json")["31"]
    assert abs(got[0] - want[0]) < 0.5 and abs(got[1] - want[1]) < 0.5, (got, want)


@pytest.mark.slow
def test_a_4000x3000_photo(tmp_path):
    rig = annotate_rig(tmp_path, size=(4000, 3000))
    with serving(rig) as url, page_at(url) as (page, errors):
        assert page.evaluate("annotate.state().scale") < 0.3  # the whole photo fits the window
        want = drag_and_save(page, "center", "8", by=(-30, -20))
        assert page.evaluate("annotate.state().dirty") is False
        assert not errors, errors
    got = read_landmarks(rig / "landmarks" / "center.json", 4000, 3000)["8"]
    assert abs(got[0] - want[0]) < 0.5 and abs(got[1] - want[1]) < 0.5, (got, want)
