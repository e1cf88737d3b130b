# Thresholds of /diagnostics (health_monitor; borfeo_ros.health holds the
# same defaults). A value beyond one makes that part WARN or ERROR.
bridge:
  feedback_rate_min: 10      # controller readings per second (Nikola's stub: 20)
  tracking_error_warn: 1.0   # x the robot file's arrival tolerance, with the face at rest
  state_age_max: 2.0         # s without borfeo/actuator_state: robot_bridge is gone
  following_share_warn: 0.8  # x the band the lag model allows: the face lags more than commissioned
  following_share_error: 1.5 # x that band: the face is not following (the bridge faults on it)
  commissioning_age_warn: 30 # days since the commissioning the bridge measures with
camera:
  rate_min: 10               # frames per second
  frame_age_max: 1.0         # s since the last frame
scorer:
  latency_warn: 0.5          # s to score a trial's frames (median of the last 10)
  latency_error: 2.0
  faces_found_min: 0.8       # fraction of the last 10 trials with a face
optimizer:
  failures_warn: 1           # failed trials in a row
  failures_error: 3          # (the run ends at ~max_consecutive_failures)
  trial_age_warn: 60         # s since the last trial while a run is going
