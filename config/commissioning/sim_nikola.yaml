# borfeo commissioning of robot nikola: how each actuator's potentiometer reads
# and how the actuator moves, measured by borfeo's commission procedure on 2026-12-20T15:57:56Z.
# Made with `scripts/commission --plant config/plants/pneumatic.yaml --axes all --out
# config/commissioning/sim_nikola.yaml`: the simulated plant
# config/plants/pneumatic.yaml (sha256
# b52982e82fe40320b3edfeeda94472ddff3f752c29a39f963cf535cc2470193e), noise seed 0, in
# virtual time (readings at 20 Hz, steps at the robot file's 25 Hz), borfeo e81c750
# Per axis: reading = reading_offset + reading_gain * command (raw units; a reversed
# axis has a negative gain); tau and dead_time (s) of a first-order lag with dead
# time fitted to a step; deadband, hysteresis and noise (reading std at rest) in
# command units; reached: the largest command level the reading confirmed; flags:
# dead, weak, reversed, coupled:xN (moving it moves xN's reading), non_monotone.
# static_map: the raw readings held at each level, going up and coming down.
# The bridge loads it via its ~commissioning parameter. It is valid for the robot
# file whose sha256 is below: re-run `rosrun borfeo commission` whenever that file changes.
format: 1
robot: nikola
robot_sha256: b12f7a9405756dd018555b1e11e0b8a202217aaa1d9142bc0b2743b57741c834
date: '2026-12-20T15:57:56Z'
source: '`scripts/commission --plant config/plants/pneumatic.yaml --axes all --out config/commissioning/sim_nikola.yaml`:
  the simulated plant config/plants/pneumatic.yaml (sha256 b52982e82fe40320b3edfeeda94472ddff3f752c29a39f963cf535cc2470193e),
  noise seed 0, in virtual time (readings at 20 Hz, steps at the robot file''s 25 Hz), borfeo e81c750'
settings:
  levels: 5
  deadband_steps: [1, 2, 3, 4, 6, 8, 11, 16]
  rest: 1.0
  window: 0.4
  deadband_window: 1.0
  min_hold: 0.5
  hold_taus: 7.0
  steady_max: 10.0
  move_duration: 0.01
  dead_span: 0.1
  weak_gain: 0.6
  saturated_slope: 0.3
  coupling_units: 5.0
  coupling_noise: 5.0
  moved_noise: 4.0
axes:
  1:
    name: upper_lid_L
    reading_gain: 0.9514
    reading_offset: 12.03
    tau: 0.1228
    dead_time: 0.0252
    deadband: 1.5
    hysteresis: 3.28
    noise: 1.564
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 71.0, 131.75, 194.12, 251.38]
      down: [13.12, 75.0, 135.88, 195.38, null]
  2:
    name: upper_lid_R
    reading_gain: 0.9345
    reading_offset: 14.75
    tau: 0.1235
    dead_time: 0.03
    deadband: 3.5
    hysteresis: 6.38
    noise: 1.626
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 72.75, 132.0, 189.38, 249.62]
      down: [16.38, 77.38, 137.88, 196.75, null]
  3:
    name: eyeball_yaw_L
    reading_gain: 0.8948
    reading_offset: 17.28
    tau: 0.1315
    dead_time: 0.03
    deadband: 2.5
    hysteresis: 4.18
    noise: 1.802
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 73.5, 129.38, 185.25, 244.62]
      down: [19.75, 75.38, 133.71, 190.25, null]
  4:
    name: eyeball_yaw_R
    reading_gain: 0.8954
    reading_offset: 16.74
    tau: 0.117
    dead_time: 0.0318
    deadband: 1.5
    hysteresis: 1.49
    noise: 1.687
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 73.0, 129.88, 189.12, 242.75]
      down: [17.38, 75.25, 131.75, 189.0, null]
  5:
    name: eyeball_pitch
    reading_gain: 0.8789
    reading_offset: 21.59
    tau: 0.1324
    dead_time: 0.0326
    deadband: 1.5
    hysteresis: 2.51
    noise: 1.647
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 76.38, 133.25, 190.0, 242.0]
      down: [22.25, 78.75, 135.88, 191.62, null]
  6:
    name: lower_lid_L
    reading_gain: 0.9511
    reading_offset: 9.25
    tau: 0.1198
    dead_time: 0.0442
    deadband: 3.5
    hysteresis: 5.34
    noise: 1.626
    reached: 214
    flags: []
    static_map:
      levels: [0, 54, 107, 160, 214]
      up: [null, 58.38, 108.88, 157.12, 211.75]
      down: [12.38, 62.88, 112.38, 164.38, null]
  7:
    name: lower_lid_R
    reading_gain: 0.9127
    reading_offset: 12.08
    tau: 0.1481
    dead_time: 0.032
    deadband: 2.5
    hysteresis: 5.3
    noise: 1.76
    reached: 214
    flags: []
    static_map:
      levels: [0, 54, 107, 160, 214]
      up: [null, 59.38, 107.12, 154.88, 205.75]
      down: [14.88, 63.5, 111.5, 160.88, null]
  8:
    name: outer_brow_raiser_L
    reading_gain: 0.9461
    reading_offset: 7.87
    tau: 0.1478
    dead_time: 0.0368
    deadband: 1.5
    hysteresis: 3.13
    noise: 1.539
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 65.88, 127.75, 189.0, 245.5]
      down: [9.25, 70.25, 130.75, 190.5, null]
  9:
    name: cheek_raiser_L
    reading_gain: 0.8969
    reading_offset: 19.28
    tau: 0.189
    dead_time: 0.0464
    deadband: 2.5
    hysteresis: 4.97
    noise: 1.397
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 74.0, 132.12, 189.88, 243.75]
      down: [20.88, 79.25, 136.88, 193.25, null]
  10:
    name: inner_brow_raiser_L
    reading_gain: 0.9332
    reading_offset: 10.89
    tau: 0.1543
    dead_time: 0.0302
    deadband: 7.0
    hysteresis: 7.1
    noise: 1.675
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 67.88, 128.38, 183.25, 246.88]
      down: [14.12, 73.12, 133.62, 192.62, null]
  11:
    name: brow_lowerer_L
    reading_gain: 0.8863
    reading_offset: 15.36
    tau: 0.1523
    dead_time: 0.0422
    deadband: 1.5
    hysteresis: 3.67
    noise: 1.696
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 69.12, 126.75, 185.12, 238.12]
      down: [17.88, 73.5, 130.88, 186.38, null]
  12:
    name: outer_brow_raiser_R
    reading_gain: 0.9563
    reading_offset: 8.56
    tau: 0.1604
    dead_time: 0.0304
    deadband: 2.5
    hysteresis: 4.14
    noise: 1.359
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 68.12, 129.12, 190.62, 248.0]
      down: [9.25, 71.88, 133.88, 194.0, null]
  13:
    name: cheek_raiser_R
    reading_gain: 0.8682
    reading_offset: 20.16
    tau: 0.2165
    dead_time: 0.034
    deadband: 5.0
    hysteresis: 7.68
    noise: 1.653
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 74.38, 128.25, 180.0, 239.62]
      down: [22.88, 78.38, 134.0, 190.25, null]
  14:
    name: inner_brow_raiser_R
    reading_gain: 0.9033
    reading_offset: 17.2
    tau: 0.1335
    dead_time: 0.0388
    deadband: 1.5
    hysteresis: 4.29
    noise: 1.572
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 72.25, 130.5, 189.25, 245.0]
      down: [19.25, 77.5, 135.12, 191.0, null]
  15:
    name: brow_lowerer_R
    reading_gain: 0.9387
    reading_offset: 11.05
    tau: 0.1635
    dead_time: 0.0442
    deadband: 1.5
    hysteresis: 2.87
    noise: 1.52
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 68.5, 130.25, 191.0, 247.12]
      down: [12.12, 73.12, 133.12, 191.57, null]
  16:
    name: cheek_puller_L
    reading_gain: 0.8633
    reading_offset: 18.38
    tau: 0.2124
    dead_time: 0.0542
    deadband: 5.0
    hysteresis: 7.94
    noise: 1.668
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 71.57, 127.25, 176.88, 235.62]
      down: [20.88, 76.0, 132.5, 187.75, null]
  17:
    name: cheek_puller_R
    reading_gain: 0.8683
    reading_offset: 15.85
    tau: 0.2384
    dead_time: 0.0456
    deadband: 1.5
    hysteresis: 5.28
    noise: 1.752
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 68.75, 124.25, 180.38, 234.5]
      down: [18.38, 73.5, 130.12, 183.5, null]
  18:
    name: lip_corner_puller_L
    reading_gain: 0.9099
    reading_offset: 15.34
    tau: 0.189
    dead_time: 0.047
    deadband: 2.5
    hysteresis: 3.4
    noise: 1.653
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 71.71, 129.75, 189.0, 244.25]
      down: [17.25, 75.0, 133.0, 191.75, null]
  19:
    name: lip_corner_depressor_L
    reading_gain: 0.9723
    reading_offset: 5.96
    tau: 0.1775
    dead_time: 0.0418
    deadband: 5.0
    hysteresis: 7.29
    noise: 1.532
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 65.75, 128.62, 185.62, 251.12]
      down: [8.0, 72.0, 133.62, 195.62, null]
  20:
    name: lip_stretcher_L
    reading_gain: 0.8831
    reading_offset: 19.98
    tau: 0.1919
    dead_time: 0.049
    deadband: 1.5
    hysteresis: 3.68
    noise: 1.613
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 73.62, 130.5, 188.62, 243.12]
      down: [23.12, 78.0, 134.25, 190.25, null]
  21:
    name: dimpler_L
    reading_gain: 0.9334
    reading_offset: 9.53
    tau: 0.1738
    dead_time: 0.0432
    deadband: 1.5
    hysteresis: 3.93
    noise: 1.758
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 66.75, 127.25, 188.0, 242.88]
      down: [11.38, 70.88, 131.12, 191.0, null]
  22:
    name: lip_corner_puller_R
    reading_gain: 0.8908
    reading_offset: 12.56
    tau: 0.2034
    dead_time: 0.0374
    deadband: 5.0
    hysteresis: 7.76
    noise: 1.727
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 68.0, 124.38, 176.88, 236.12]
      down: [14.62, 72.25, 130.0, 187.75, null]
  23:
    name: lip_corner_depressor_R
    reading_gain: 0.9388
    reading_offset: 9.51
    tau: 0.1861
    dead_time: 0.0486
    deadband: 1.5
    hysteresis: 4.17
    noise: 1.477
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 67.62, 126.62, 188.0, 246.5]
      down: [11.88, 71.5, 131.62, 190.88, null]
  24:
    name: lip_stretcher_R
    reading_gain: 0.9216
    reading_offset: 18.85
    tau: 0.1919
    dead_time: 0.0444
    deadband: 1.5
    hysteresis: 3.3
    noise: 1.629
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 74.62, 135.88, 195.75, 249.38]
      down: [20.75, 79.38, 138.62, 197.38, null]
  25:
    name: dimpler_R
    reading_gain: 0.8763
    reading_offset: 15.19
    tau: 0.1712
    dead_time: 0.0316
    deadband: 5.0
    hysteresis: 7.47
    noise: 1.835
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 69.38, 125.75, 176.88, 235.25]
      down: [17.38, 73.5, 131.0, 187.12, null]
  26:
    name: lip_pucker_L
    reading_gain: 0.926
    reading_offset: 6.86
    tau: 0.1719
    dead_time: 0.04
    deadband: 2.5
    hysteresis: 4.41
    noise: 1.6
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 64.25, 122.12, 182.12, 241.25]
      down: [9.88, 67.5, 127.38, 185.88, null]
  27:
    name: lip_pucker_R
    reading_gain: 0.8954
    reading_offset: 12.05
    tau: 0.1846
    dead_time: 0.0376
    deadband: 1.5
    hysteresis: 2.92
    noise: 1.574
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 66.5, 125.38, 184.14, 237.0]
      down: [13.75, 70.88, 128.62, 184.38, null]
  28:
    name: upper_lip_funneler
    reading_gain: 0.9667
    reading_offset: 8.23
    tau: 0.1731
    dead_time: 0.0442
    deadband: 5.0
    hysteresis: 7.63
    noise: 1.275
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 67.38, 129.25, 188.38, 249.75]
      down: [11.0, 72.75, 136.5, 197.88, null]
  29:
    name: lower_lip_depressor
    reading_gain: 0.8746
    reading_offset: 18.33
    tau: 0.2074
    dead_time: 0.0478
    deadband: 2.5
    hysteresis: 6.53
    noise: 1.757
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 71.75, 126.75, 182.75, 239.0]
      down: [21.0, 77.62, 133.0, 187.75, null]
  30:
    name: upper_lip_raiser
    reading_gain: 0.9004
    reading_offset: 11.3
    tau: 0.1682
    dead_time: 0.0484
    deadband: 1.5
    hysteresis: 2.22
    noise: 1.612
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 66.25, 125.62, 185.0, 237.5]
      down: [12.5, 70.0, 129.0, 183.88, null]
  31:
    name: mouth_x31
    reading_gain: 0.9372
    reading_offset: 15.42
    tau: 0.1838
    dead_time: 0.0366
    deadband: 5.0
    hysteresis: 7.25
    noise: 1.669
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 72.88, 133.0, 190.25, 250.12]
      down: [17.5, 78.62, 139.25, 198.62, null]
  32:
    name: jaw_drop
    reading_gain: 0.8413
    reading_offset: 19.35
    tau: 0.2502
    dead_time: 0.0476
    deadband: 2.5
    hysteresis: 5.15
    noise: 1.907
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 71.25, 123.75, 178.38, 232.0]
      down: [22.0, 75.25, 129.0, 182.12, null]
  33:
    name: head_1
    reading_gain: 0.9501
    reading_offset: 6.85
    tau: 0.2407
    dead_time: 0.059
    deadband: 2.5
    hysteresis: 3.95
    noise: 1.788
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 64.5, 127.0, 188.25, 245.38]
      down: [8.71, 70.12, 130.38, 190.5, null]
  34:
    name: head_2
    reading_gain: 0.9197
    reading_offset: 12.62
    tau: 0.2423
    dead_time: 0.0612
    deadband: 5.0
    hysteresis: 9.02
    noise: 1.708
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 69.12, 127.38, 181.0, 244.38]
      down: [15.75, 75.12, 134.0, 193.25, null]
  35:
    name: head_3
    reading_gain: 0.8738
    reading_offset: 18.56
    tau: 0.2364
    dead_time: 0.0572
    deadband: 1.5
    hysteresis: 3.24
    noise: 1.599
    reached: 255
    flags: []
    static_map:
      levels: [0, 64, 128, 191, 255]
      up: [null, 71.12, 129.12, 186.5, 238.12]
      down: [20.5, 76.25, 132.62, 186.38, null]
