"""The bottom layer: camera model, mesh operations and topology, ray scene, RBF, similarity, LM solver, COLMAP conversion, figures.

Pure functions and small data types over NumPy arrays. Imports no other workbench package; raises
ValueError (or a typed exception) in parameter terms, and the stages turn that into the one-line
``file: field: what`` error.
"""
