# Nikola's expression library: poses as differences from the neutral pose
# (axis id: value). Sources: the single action-unit poses and the human-coded
# prototypes (Sato et al. 2022) as listed by the BORFEO authors.
#
# Names: `neutral`, `AU<n>` single action units, `prototype_<emotion>` and
# `prototype_<emotion>_open` (the mouth-open variants of the human study).
# A bare emotion name (`sadness`) means the optimized best once a run has
# saved one (see the library under the runs root), else the prototype.
robot: nikola

mouth_open: {28: 255, 29: 255, 32: 255}

prototypes:
  neutral: {}
  anger: {1: 0, 2: 0, 6: 255, 7: 255, 11: 255, 15: 255}
  disgust: {30: 255}
  fear: {1: 0, 2: 0, 8: 255, 10: 255, 11: 255, 12: 255, 14: 255, 15: 255, 20: 255, 24: 255}
  # The published pose sets the lower lids to 255 with the upper lids at
  # neutral (86): 341 breaks the lid-collision limit x1 + x6 <= 300, which
  # the safety gate enforces, so the lower lids stop at 214 here.
  happiness: {6: 214, 7: 214, 9: 255, 13: 255, 16: 255, 17: 255, 18: 255, 22: 255}
  sadness: {10: 255, 11: 255, 14: 255, 15: 255, 19: 255, 23: 255}
  surprise: {1: 0, 2: 0, 8: 255, 10: 128, 12: 255, 14: 128}

# Extra changes of a prototype's mouth-open variant, on top of mouth_open.
open_variant_extra:
  surprise: {10: 255, 14: 255}

single_au:
  AU1:  {10: 255, 14: 255}
  AU2:  {8: 255, 12: 255}
  AU4:  {11: 255, 15: 255}
  AU5:  {1: 0, 2: 0}
  AU6:  {6: 214, 7: 214, 9: 255, 13: 255}   # lower lids capped at 214 like happiness
  AU7:  {6: 214, 7: 214}
  AU10: {30: 255}
  AU12: {18: 255, 22: 255}
  LAU12: {16: 255, 17: 255}
  AU14: {21: 255, 25: 255}
  AU15: {19: 255, 23: 255}
  AU16: {29: 255}
  AU18: {26: 255, 27: 255}
  AU20: {20: 255, 24: 255}
  AU22: {26: 255, 27: 255, 29: 255}
  AU25: {28: 255, 29: 255, 32: 255}
  AU26: {32: 255}
  AU43: {1: 255, 2: 255}
