# Expression presets: muscle activations in [0, 1] plus a jaw angle (degrees, > 0 opens).
# Muscles are named by base name (acting on both sides: zygomatic_major -> zygomatic_major_l and
# zygomatic_major_r) or by a full name for one side. The FACS action units each preset follows
# are given in its doc; the six basic emotions follow Ekman's prototypes.
gains:
  linear_waters_mm: 12.0    # K of a linear muscle at activation 1, Waters' unit-direction form (mm)
  linear_paper: 0.24        # the same for the paper's unnormalised form (fraction of |V1 - P|)
  sphincter: 0.8            # K of a sphincter at activation 1 (fraction of the in-plane offset)
  muscle:                   # per-muscle factors on the gain of its kind
    orbicularis_oculi: 0.5  # the lids close by turning (lids.py); the ring narrows the eye, raises the cheek
    corrugator: 1.6         # a short muscle: AU4 must lower and gather the brows visibly
    orbicularis_oris: 1.4   # the lips narrow visibly in a pucker and pressed lips
  bulge:                    # sphincters: forward push per mm of skin gathered in (muscles.py)
    orbicularis_oris: 2.0   # the lips, gathered, push forward (a pucker)
presets:
  neutral:
    doc: rest pose
  smile:
    doc: AU6+12(+14), a closed-lips smile, corners pulled up and out
    muscles: {zygomatic_major: 0.9, risorius: 0.2, orbicularis_oculi: 0.1}
  broad_smile:
    doc: AU6+12+25, lips parted, cheeks raised
    muscles: {zygomatic_major: 1.0, risorius: 0.35, levator_labii_superioris: 0.35, orbicularis_oculi: 0.15}
    jaw_deg: 6.0
  surprise:
    doc: AU1+2+5+26, brows up, jaw dropped
    muscles: {frontalis_inner: 1.0, frontalis_outer: 0.9}
    jaw_deg: 14.0
  anger:
    doc: AU4+7+23, brows lowered and drawn together, lips pressed
    # corrugator 0.45: the brows' middle (iBUG 19/24) moves 6.5 mm down and in on both sides; at 1.0 the
    # 19 mm pull folds the skin between the brows and the fold guard keeps 4.7 / 2.2 mm (sample fit)
    muscles: {corrugator: 0.45, orbicularis_oculi: 0.4, orbicularis_oris: 0.3, levator_labii_superioris: 0.25}
  sadness:
    doc: AU1+4+15+17, inner brows up, mouth corners down
    muscles: {frontalis_inner: 0.8, corrugator: 0.45, depressor_anguli_oris: 1.0, mentalis: 0.45}
  disgust:
    doc: AU9+10+15, upper lip raised, nose wrinkled, corners down
    muscles: {levator_labii_superioris: 1.0, corrugator: 0.45, orbicularis_oculi: 0.2, depressor_anguli_oris: 0.35, mentalis: 0.3}
  fear:
    doc: AU1+2+4+20+26, brows up and together, lips stretched (risorius, platysma), jaw dropped
    muscles: {frontalis_inner: 0.9, frontalis_outer: 0.45, corrugator: 0.5, risorius: 0.8, platysma: 0.5, depressor_anguli_oris: 0.3}
    jaw_deg: 8.0
  pucker:
    doc: AU18, lips pushed together
    muscles: {orbicularis_oris: 1.0, mentalis: 0.25}
  jaw_open:
    doc: AU26/27, jaw dropped 20 degrees
    jaw_deg: 20.0
  blink:
    doc: AU45, eyes closed
    muscles: {orbicularis_oculi: 1.0}
  brow_raise:
    doc: AU1+2, both brows raised
    muscles: {frontalis_inner: 1.0, frontalis_outer: 1.0}
