# Apple ARKit's 52 face blendshapes, in Apple's order, as this rig makes them.
#
# Each shape is what the rig does at weight 1: muscle activations (full names: "_l" is the
# subject's left, +x; ARKit's "Left" is the face's own left, so eyeBlinkLeft closes the subject's
# left eye), a jaw angle (deg, > 0 opens) and, where no muscle of the card can make the motion, a
# documented corrective (docs/method.md#arkit-blendshapes):
#   eye:       {side: l|r, yaw_deg, pitch_deg}  the eyeball turned about its centre (+yaw towards +x,
#              +pitch up); the lids stay (a look is the eye's motion)
#   jaw_shift_mm: [x, y, z]                    the mandible translated, each vertex by its jaw weight
#   jaw_yaw_deg: a                             the mandible turned about the vertical through the middle
#              of the jaw axis (+a takes the chin towards +x), each vertex by its jaw weight times a
#   shift:     [{at: [landmarks], radius_mm, mm: [x, y, z]}]  skin near the landmarks' mean moved,
#              fading smoothly to 0 at radius_mm (eyeballs, teeth and the mouth cavity stay)
#   puff:      [{at, radius_mm, mm}]            the same, along the skin's outward normals (mm: a length)
#   close:     {shape, upper, lower, radius_mm} the lips brought together by the gap another shape opens
#              between landmarks upper and lower: the upper lip down by half of it, the lower lip up
#              by half (told apart by their jaw weights), fading to 0 at radius_mm from the mouth's
#              middle; mouthClose on jawOpen keeps the lips together
# facs: the FACS action unit(s) the shape stands for (Ekman & Friesen; AU numbers).
shapes:
  eyeBlinkLeft:       {facs: "AU45", muscles: {orbicularis_oculi_l: 1.0}}
  eyeLookDownLeft:    {facs: "AU64", eye: {side: l, pitch_deg: -25}}
  eyeLookInLeft:      {facs: "AU62 (left eye towards the nose)", eye: {side: l, yaw_deg: -25}}
  eyeLookOutLeft:     {facs: "AU61 (left eye away from the nose)", eye: {side: l, yaw_deg: 25}}
  eyeLookUpLeft:      {facs: "AU63", eye: {side: l, pitch_deg: 20}}
  eyeSquintLeft:      {facs: "AU7", muscles: {orbicularis_oculi_l: 0.4}}
  eyeWideLeft:        {facs: "AU5 (levator palpebrae: no Waters muscle)", shift: [{at: ["43", "44"], radius_mm: 9, mm: [0, 2.5, 0.5]}]}
  eyeBlinkRight:      {facs: "AU45", muscles: {orbicularis_oculi_r: 1.0}}
  eyeLookDownRight:   {facs: "AU64", eye: {side: r, pitch_deg: -25}}
  eyeLookInRight:     {facs: "AU61 (right eye towards the nose)", eye: {side: r, yaw_deg: 25}}
  eyeLookOutRight:    {facs: "AU62 (right eye away from the nose)", eye: {side: r, yaw_deg: -25}}
  eyeLookUpRight:     {facs: "AU63", eye: {side: r, pitch_deg: 20}}
  eyeSquintRight:     {facs: "AU7", muscles: {orbicularis_oculi_r: 0.4}}
  eyeWideRight:       {facs: "AU5 (levator palpebrae: no Waters muscle)", shift: [{at: ["37", "38"], radius_mm: 9, mm: [0, 2.5, 0.5]}]}
  jawForward:         {facs: "AU29", jaw_shift_mm: [0, 0, 5]}
  jawLeft:            {facs: "AU30 (to the subject's left)", jaw_yaw_deg: 4}
  jawRight:           {facs: "AU30 (to the subject's right)", jaw_yaw_deg: -4}
  jawOpen:            {facs: "AU26/27", jaw_deg: 18}
  mouthClose:         {facs: "AU26 with the lips kept closed (a corrective on jawOpen)", close: {shape: jawOpen, upper: "62", lower: "66", radius_mm: 20}}
  mouthFunnel:        {facs: "AU22+25", muscles: {orbicularis_oris: 0.8}, jaw_deg: 4}
  mouthPucker:        {facs: "AU18", muscles: {orbicularis_oris: 1.0, mentalis_l: 0.25, mentalis_r: 0.25}}
  mouthLeft:          {facs: "no single AU: both lips to the subject's left", shift: [{at: ["48", "54", "51", "57"], radius_mm: 32, mm: [6, 0, 0]}]}
  mouthRight:         {facs: "no single AU: both lips to the subject's right", shift: [{at: ["48", "54", "51", "57"], radius_mm: 32, mm: [-6, 0, 0]}]}
  mouthSmileLeft:     {facs: "AU12", muscles: {zygomatic_major_l: 1.0}}
  mouthSmileRight:    {facs: "AU12", muscles: {zygomatic_major_r: 1.0}}
  mouthFrownLeft:     {facs: "AU15", muscles: {depressor_anguli_oris_l: 1.0}}
  mouthFrownRight:    {facs: "AU15", muscles: {depressor_anguli_oris_r: 1.0}}
  mouthDimpleLeft:    {facs: "AU14", muscles: {buccinator_l: 0.3}}
  mouthDimpleRight:   {facs: "AU14", muscles: {buccinator_r: 0.3}}
  mouthStretchLeft:   {facs: "AU20", muscles: {risorius_l: 1.0, platysma_l: 0.4}}
  mouthStretchRight:  {facs: "AU20", muscles: {risorius_r: 1.0, platysma_r: 0.4}}
  mouthRollLower:     {facs: "AU28 (lower lip)", shift: [{at: ["57", "66"], radius_mm: 12, mm: [0, 2, -3]}]}
  mouthRollUpper:     {facs: "AU28 (upper lip)", shift: [{at: ["51", "62"], radius_mm: 12, mm: [0, -2, -3]}]}
  mouthShrugLower:    {facs: "AU17", muscles: {mentalis_l: 1.0, mentalis_r: 1.0}}
  mouthShrugUpper:    {facs: "AU10 (slight) with the upper lip pushed out", muscles: {levator_labii_superioris_l: 0.15, levator_labii_superioris_r: 0.15},
                       shift: [{at: ["51"], radius_mm: 14, mm: [0, 1.5, 1.5]}]}
  mouthPressLeft:     {facs: "AU24", muscles: {mentalis_l: 0.3}, shift: [{at: ["55", "65"], radius_mm: 12, mm: [0, 1.5, 0]}]}
  mouthPressRight:    {facs: "AU24", muscles: {mentalis_r: 0.3}, shift: [{at: ["59", "67"], radius_mm: 12, mm: [0, 1.5, 0]}]}
  mouthLowerDownLeft: {facs: "AU16", muscles: {depressor_labii_inferioris_l: 0.5}}
  mouthLowerDownRight: {facs: "AU16", muscles: {depressor_labii_inferioris_r: 0.5}}
  mouthUpperUpLeft:   {facs: "AU10", muscles: {levator_labii_superioris_l: 1.0}}
  mouthUpperUpRight:  {facs: "AU10", muscles: {levator_labii_superioris_r: 1.0}}
  browDownLeft:       {facs: "AU4", muscles: {corrugator_l: 0.5, procerus_l: 0.5}}
  browDownRight:      {facs: "AU4", muscles: {corrugator_r: 0.5, procerus_r: 0.5}}
  browInnerUp:        {facs: "AU1", muscles: {frontalis_inner_l: 1.0, frontalis_inner_r: 1.0}}
  browOuterUpLeft:    {facs: "AU2", muscles: {frontalis_outer_l: 1.0}}
  browOuterUpRight:   {facs: "AU2", muscles: {frontalis_outer_r: 1.0}}
  cheekPuff:          {facs: "AU34", puff: [{at: ["54", "13"], radius_mm: 26, mm: 6}, {at: ["48", "3"], radius_mm: 26, mm: 6}]}
  cheekSquintLeft:    {facs: "AU6", muscles: {orbicularis_oculi_l: 0.25, zygomatic_major_l: 0.15}}
  cheekSquintRight:   {facs: "AU6", muscles: {orbicularis_oculi_r: 0.25, zygomatic_major_r: 0.15}}
  noseSneerLeft:      {facs: "AU9", muscles: {levator_labii_superioris_alaeque_nasi_l: 0.6, levator_labii_superioris_l: 0.2, corrugator_l: 0.15}}
  noseSneerRight:     {facs: "AU9", muscles: {levator_labii_superioris_alaeque_nasi_r: 0.6, levator_labii_superioris_r: 0.2, corrugator_r: 0.15}}
  tongueOut:          {facs: "AU19 (the card has no tongue: the jaw opens to let it out)", jaw_deg: 8}
