"""The generic head model: its card format and in-memory model (``model``), the parametric
head builder (``shape``, ``sdf``, ``meshing``, ``features``, ``rigging``, ``builder``) and the
anthropometric check of a generic head against real heads (``anthropometry``)."""
