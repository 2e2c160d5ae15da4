"""The typed exception core functions raise for a bad value of a named field.

Core code knows fields (``K``, ``cameras[0].R``) but not files; the caller that read the file adds
the file name when it turns :class:`FieldError` into the user-facing ``file: field: what`` error.
"""

from __future__ import annotations


class FieldError(ValueError):
    """A bad value of one named field.

    Parameters
    ----------
    field : str
        The key or element at fault, e.g. ``"cameras[0].K"``.
    message : str
        What was expected or what is wrong, in one short sentence.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = " ".join(str(message).split())
        super().__init__(f"{field}: {self.message}")
