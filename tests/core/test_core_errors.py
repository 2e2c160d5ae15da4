"""core.errors: FieldError is a ValueError naming a field; rig.rigfile adds the file name for users."""

import numpy as np
import pytest

from workbench.core.camera import Camera
from workbench.core.errors import FieldError
from workbench.errors import InputError
from workbench.rig.rigfile import camera_from_entry


def test_field_error_is_a_value_error_with_one_line_message():
    e = FieldError("cameras[0].K", "expected\n  a matrix")
    assert isinstance(e, ValueError) and e.field == "cameras[0].K" and e.message == "expected a matrix"
    assert str(e) == "cameras[0].K: expected a matrix"


def test_camera_entry_errors_name_file_and_field():
    cam = Camera("c", 64, 48, np.diag([50.0, 50.0, 1.0]), np.eye(3), np.zeros(3))
    d = cam.to_dict() | {"width": 0}
    with pytest.raises(FieldError):
        Camera.from_dict(d, "cameras[2]")
    with pytest.raises(InputError) as e:
        camera_from_entry(d, "rig.yaml", "cameras[2]")
    assert str(e.value) == "rig.yaml: cameras[2].width: expected a positive integer, got 0"
