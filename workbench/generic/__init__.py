"""The generic head model: its card format and in-memory model (``model``), the parametric
head builder (``shape``, ``sdf``, ``meshing``, ``features``, ``rigging``, ``builder``) and the
anthropometric check of a generic head against real heads (``anthropometry``), and a card from
your own head mesh (``card_maker``, ``card_landmarks``, ``card_regions``; ``workbench card``, ``cli``)."""
