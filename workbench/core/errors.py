"""The typed exception the algorithms raise for a bad value of a named field or parameter.

Algorithms know arrays, parameters and fields (``K``, ``cameras[0].R``, ``centers``), not files:
they raise :class:`FieldError` (a ``ValueError``), and the stage or reader that read the input
adds the file name when it turns it into the user-facing ``file: field: what``
:class:`~workbench.errors.InputError`.
"""

from __future__ import annotations


class FieldError(ValueError):
    """A bad value of one named field or parameter.

    Parameters
    ----------
    field : str
        The key, parameter or element at fault, e.g. ``"cameras[0].K"``, ``"centers"``, a
        landmark name (``""`` when the whole input is).
    message : str
        What was expected or what is wrong, in one short sentence.
    where : str, optional
        The caller's own label for the input at fault, when the caller passed labels in (e.g.
        ``triangulate``'s per-view ``sources``); None otherwise.
    """

    def __init__(self, field: str, message: str, where: str | None = None):
        self.field = field
        self.message = " ".join(str(message).split())
        self.where = where
        super().__init__(f"{field}: {self.message}" if field else self.message)
