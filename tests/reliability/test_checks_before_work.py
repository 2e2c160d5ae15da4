"""The checks of every camera's image, mask and landmarks when a run starts (workbench.input_checks):
their messages, their tolerances, and that they run before any stage works."""

import cv2
import numpy as np
import pytest

from workbench.errors import InputError
from workbench.input_checks import check_image, check_landmarks_on_head, check_mask, head_margin_px
from workbench.io.images import read_header


def _mask(tmp_path, values=(0, 255), name="m.png"):
    m = np.full((40, 60), values[0], np.uint8)
    m[10:30, 20:40] = values[1]
    cv2.imwrite(str(tmp_path / name), m)
    return tmp_path / name


def test_a_mask_of_zeros_and_ones_says_what_values_it_has(tmp_path):
    with pytest.raises(InputError) as e:
        check_mask(_mask(tmp_path, (0, 1)), (60, 40), "cameras[0].mask")
    assert "cameras[0].mask: mask values are {0, 1}, expected 0 and 255" in str(e.value)


def test_a_binary_mask_passes_and_comes_back_as_bool(tmp_path):
    m = check_mask(_mask(tmp_path), (60, 40), "cameras[0].mask")
    assert m.dtype == bool and m.sum() == 400


@pytest.mark.parametrize("value,word", [(0, "empty"), (255, "full")])
def test_an_empty_or_full_mask_is_refused(tmp_path, value, word):
    with pytest.raises(InputError, match=f"the head mask is {word}"):
        check_mask(_mask(tmp_path, (value, value)), (60, 40), "cameras[0].mask")


def test_a_colour_png_mask_of_black_and_white_is_accepted(tmp_path):
    p = _mask(tmp_path)
    cv2.imwrite(str(p), cv2.cvtColor(cv2.imread(str(p), 0), cv2.COLOR_GRAY2BGR))
    assert check_mask(p, (60, 40), "m").sum() == 400


def test_image_headers_give_size_depth_colour_and_completeness(tmp_path):
    rgb = np.zeros((30, 50, 3), np.uint8)
    rgb[..., 2] = 200
    for ext in ("png", "jpg"):
        cv2.imwrite(str(tmp_path / f"c.{ext}"), rgb)
        cv2.imwrite(str(tmp_path / f"g.{ext}"), rgb[..., 2])
        c, g = read_header(tmp_path / f"c.{ext}"), read_header(tmp_path / f"g.{ext}")
        assert (c.width, c.height, c.bit_depth, c.colour, c.complete) == (50, 30, 8, True, True), ext
        assert (g.colour, g.complete) == (False, True), ext
        data = (tmp_path / f"c.{ext}").read_bytes()
        (tmp_path / f"t.{ext}").write_bytes(data[: len(data) - 20])
        assert not read_header(tmp_path / f"t.{ext}").complete, ext
    cv2.imwrite(str(tmp_path / "d.png"), rgb.astype(np.uint16) * 257)
    assert read_header(tmp_path / "d.png").bit_depth == 16
    assert read_header(tmp_path / "c.png").format == "PNG" and read_header(tmp_path / "c.jpg").format == "JPEG"


def test_a_greyscale_image_is_refused_only_where_colour_is_needed(tmp_path):
    cv2.imwrite(str(tmp_path / "g.png"), np.full((30, 50), 90, np.uint8))
    check_image(tmp_path / "g.png", (50, 30), "cameras[1].image")
    with pytest.raises(InputError, match="cameras\\[1\\].image: a greyscale image, but the texture stage needs colour"):
        check_image(tmp_path / "g.png", (50, 30), "cameras[1].image", colour=True)


def test_landmarks_on_the_silhouette_pass_and_far_ones_are_named(tmp_path):
    mask = np.zeros((200, 300), bool)
    mask[50:150, 100:200] = True
    margin = head_margin_px((300, 200))
    on_edge = {"0": np.array([100.0 - 0.8 * margin, 80.0]), "8": np.array([150.0, 100.0])}
    check_landmarks_on_head(on_edge, mask, tmp_path / "l.json", tmp_path / "m.png", "cameras[0].mask")
    far = on_edge | {"30": np.array([20.0, 20.0]), "33": np.array([150.0, 90.0])}
    with pytest.raises(InputError) as e:
        check_landmarks_on_head(far, mask, tmp_path / "l.json", tmp_path / "m.png", "cameras[0].mask")
    assert str(e.value).startswith(f"{tmp_path / 'l.json'}: 30: point [20.0, 20.0] lies")


def test_landmarks_mostly_off_the_mask_blame_the_mask(tmp_path):
    mask = np.zeros((200, 300), bool)
    mask[50:150, 100:200] = True
    pts = {str(k): np.array([10.0 + 5 * k, 10.0]) for k in range(5)} | {"30": np.array([150.0, 100.0])}
    with pytest.raises(InputError) as e:
        check_landmarks_on_head(pts, mask, tmp_path / "l.json", tmp_path / "m.png", "cameras[2].mask")
    assert str(e.value).startswith(f"{tmp_path / 'm.png'}: cameras[2].mask: 5 of the 6 landmarks")


def test_an_image_neither_png_nor_jpeg_is_decoded_and_held_to_the_same_rules(tmp_path):
    cv2.imwrite(str(tmp_path / "g.bmp"), np.full((30, 50), 90, np.uint8))
    check_image(tmp_path / "g.bmp", (50, 30), "cameras[0].image")
    with pytest.raises(InputError, match="greyscale"):
        check_image(tmp_path / "g.bmp", (50, 30), "cameras[0].image", colour=True)
    with pytest.raises(InputError, match="image is 50x30, the rig says 60x30"):
        check_image(tmp_path / "g.bmp", (60, 30), "cameras[0].image")
