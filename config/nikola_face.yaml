# Nikola's simulated face (borfeo_ros.simface; see docs/simface.md).
# Everything the simulated face knows about this robot is here and in
# nikola.yaml. The part above the marker line is hand-written; the part
# below it is written by `scripts/calibrate_face --write`.
robot: nikola

# The neutral photo that is warped (a folder made by scripts/make_face_twin).
# Grace Hopper (public domain) stands in until a lab makes a twin of its own
# robot's neutral face; paths are relative to the package root.
base_face: data/faces/grace_hopper
image_mirrored: false          # the camera shows the robot's left on the image right

mesh:
  model: feat:au_to_mesh_pls_v4.npz   # Py-Feat's AU -> 478-vertex mesh PLS model
  # Calibrated intensities a are OpenFace/5; the mesh model takes detector
  # probabilities p, which saturate: p = 1 - exp(-input_k a) (OpenFace 1,
  # "trace" -> 0.5; OpenFace 3, "marked" -> 0.88).
  input_k: 3.5
  # The PLS model predicts the mean face at a probability, not the apex of
  # an action: amplitude scales its displacements (docs/simface.md).
  amplitude: 2.2
  # Robot AU names -> the mesh model's AUs (weights). AUs the model has map
  # one to one; the model has no AU16, AU18, AU22, AU43 is eyes closed.
  au_to_mesh:
    AU1: {AU01: 1.0}
    AU2: {AU02: 1.0, AU01: 0.5}        # the model's AU02 mostly widens the brows; AU01 lifts them
    AU4: {AU04: 1.0}
    AU5: {AU05: 1.0}
    AU6: {AU06: 1.0}
    AU7: {AU07: 1.0}
    AU9: {AU09: 1.0}
    AU10: {AU10: 1.0}
    AU12: {AU12: 1.0}
    AU14: {AU14: 1.0}
    AU15: {AU15: 1.0}
    AU20: {AU20: 1.0}
    AU25: {AU25: 1.0, AU26: 0.3}       # lips part: the model's AU25 alone barely moves the lips
    AU26: {AU26: 1.0}
    AU43: {AU43: 1.0}
    AU16: {AU26: 0.35, AU25: 1.0, AU20: 0.25}   # lower lip depressor: lower lip down, lips apart
    AU18: {AU23: 1.0, AU24: 0.3}                # lip pucker: lips narrow and push forward
    AU22: {AU23: 0.8, AU25: 1.0, AU26: 0.15}    # lip funneler: narrow and parted

# How calibrate_face fits the gains (data: OpenFace on the real robot).
calibration_setup:
  data: data/faces/calibration/nikola-checker-poses.csv
  # OpenFace has no AU43 intensity; AU45 (blink) measures lid closure.
  measured_as: {AU43: AU45}
  # Extra AUs an axis drives besides its own (fitted, prior 0).
  couplings:
    - {axis: 32, au: AU25}     # the jaw drop parts the lips
    - {axis: 29, au: AU25}     # the lower lip depressor parts the lips
    - {axis: 30, au: AU9}      # the upper lip raiser wrinkles the nose sides
  prior_gain: 0.3
  # MAP: gains ~ prior_gain +- prior_sd, OpenFace noise noise_sd (0..1 scale)
  prior_sd: 0.15
  noise_sd: 0.1
  # Every axis visibly moves its own AU (the single-AU poses of the robot
  # file): at full travel at least 0.15 (OpenFace ~0.75), whatever the fit
  # says. x1/x2 = 255 closes the eyes (the authors' notes), which OpenFace's
  # AU45 (a blink detector) under-reads: AU43 at least 0.65.
  min_gain: {default: 0.15, AU43: 0.65}
  max_gain: 1.0
  f_scale: 0.1
  fit_response: true

# ---- calibrated by scripts/calibrate_face: everything below this line is rewritten ----
actuation:
  response: {dead_zone: 0.0026, saturation: 1.0}
  gains:
    1: {AU43: 0.65, AU5: 0.15}
    2: {AU43: 0.65, AU5: 0.15}
    6: {AU7: 0.3621}
    7: {AU7: 0.3621}
    8: {AU2: 0.193}
    9: {AU6: 0.15}
    10: {AU1: 0.1744}
    11: {AU4: 0.2061}
    12: {AU2: 0.193}
    13: {AU6: 0.15}
    14: {AU1: 0.1744}
    15: {AU4: 0.2061}
    16: {AU12: 0.2043}
    17: {AU12: 0.2043}
    18: {AU12: 0.15}
    19: {AU15: 0.2584}
    20: {AU20: 0.15}
    21: {AU14: 0.2261}
    22: {AU12: 0.15}
    23: {AU15: 0.2584}
    24: {AU20: 0.15}
    25: {AU14: 0.2261}
    26: {AU18: 0.3}
    27: {AU18: 0.3}
    28: {AU25: 0.3024}
    29: {AU16: 0.3, AU25: 0.0935}
    30: {AU10: 0.1581, AU9: 0.0102}
    32: {AU26: 0.2772, AU25: 0.2601}
calibration:
  fitted: '2026-12-13T04:10:02Z'
  data: data/faces/calibration/nikola-checker-poses.csv
  n_poses: 14
  r2_fit: 0.216
  r2_leave_one_out: -0.066
  rmse_fit: 0.423
  rmse_leave_one_out: 0.493
  rmse_mean_only: 0.478
  openface_baseline: {AU43: 0.05, AU5: 0.0, AU7: 0.39, AU2: 0.05, AU6: 0.0, AU1: 0.62, AU4: 0.06, AU12: 0.39,
    AU15: 0.11, AU20: 0.84, AU14: 0.67, AU25: 0.77, AU10: 0.03, AU9: 0.11, AU26: 1.67}
  per_au_r2_leave_one_out: {AU43: -4.03, AU5: 0.03, AU7: -0.18, AU2: 0.26, AU6: -9.83, AU1: -0.7, AU4: -0.77,
    AU12: -0.34, AU15: 0.35, AU20: -0.56, AU14: -0.16, AU25: 0.59, AU10: -0.2, AU9: -0.15, AU26: 0.3}
  unexplained: [AU17, AU23]
