"""Face Rig Workbench: individual 3D heads from a calibrated multi-camera rig.

The method is Kim (2013), "Realistic individual 3D face modeling"; equation numbers in
docstrings, e.g. ``Eq. (9)``, are that paper's.
"""

__version__ = "0.1.0"
