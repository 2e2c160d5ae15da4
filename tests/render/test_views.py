"""Look-at and orbit cameras: where the target lands, which way is up, framing, resizing."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.render.views import bounding_sphere, look_at, look_at_camera, orbit_camera, orbit_direction, resized


def test_look_at_puts_target_on_axis_and_up_upwards():
    eye, target = np.array([300.0, 200.0, 900.0]), np.array([10.0, -20.0, 5.0])
    cam = look_at_camera(eye, target, 640, 480, 800.0)
    uv, z = cam.project(np.stack([target, target + [0, 50.0, 0]]))
    assert np.allclose(uv[0], [319.5, 239.5]) and z[0] == pytest.approx(np.linalg.norm(eye - target))
    assert uv[1, 1] < uv[0, 1]  # world +y is up in the image (smaller row)
    assert np.allclose(cam.center, eye) and np.allclose(cam.R @ cam.R.T, np.eye(3)) and np.linalg.det(cam.R) == pytest.approx(1)


def test_look_at_roll_turns_the_image():
    R0, _ = look_at(np.array([0, 0, 1000.0]), np.zeros(3))
    R1, _ = look_at(np.array([0, 0, 1000.0]), np.zeros(3), roll_deg=90)
    assert np.allclose(R1[2], R0[2]) and np.allclose(R1[0], -R0[1])


def test_orbit_azimuth_convention_and_framing():
    c = np.array([5.0, 10.0, -3.0])
    front = orbit_camera(c, 100.0, 0.0, size=(400, 300))
    left = orbit_camera(c, 100.0, 90.0, size=400)
    assert np.allclose(front.center - c, [0, 0, 300]) and np.allclose(left.center - c, [300, 0, 0])
    assert np.allclose(orbit_direction(0, 90), [0, 1, 0])
    top = orbit_camera(c, 100.0, 0.0, 90.0)  # straight down: still a valid camera
    assert np.allclose(top.project(c[None])[0], [[239.5, 239.5]])
    # a radius across the view at the centre's depth spans 1/1.1 of the half of the shorter side
    uv, _ = front.project(np.array([c + [0, 100.0, 0]]))
    assert 149.5 - uv[0, 1] == pytest.approx(150 / 1.1)


def test_resized_scales_projections():
    cam = look_at_camera(np.array([100.0, 50, 800]), np.zeros(3), 640, 480, 900.0)
    small = resized(cam, 320, 240)
    X = np.random.default_rng(0).uniform(-80, 80, size=(20, 3))
    a, b = cam.project(X)[0], small.project(X)[0]
    assert np.allclose((a + 0.5) / 2 - 0.5, b)


def test_bounding_sphere():
    c, r = bounding_sphere(np.array([[0, 0, 0], [10, 4, 2.0]]))
    assert np.allclose(c, [5, 2, 1]) and r == 5.0
