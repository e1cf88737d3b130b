# Nikola (RIKEN): 35 pneumatic actuators, each commanded 0..255.
# Everything borfeo knows about this robot is in this file and in
# expressions.yaml; another face robot needs its own pair of files, no code.
# A command is always all axes, in id order (axis 1 first).
name: nikola
description: RIKEN android Nikola, child face, 35 pneumatic actuators
# Named poses (prototypes, single action units), relative to this file.
expressions: expressions.yaml

# id: 1-based position in a command. au: the FACS action unit the axis drives
# when raised above neutral (null: none / not facial). au_below_neutral: the
# AU shown when the axis goes below its neutral value (upper lids: 0 opens
# the eyes wide, AU5). side: L, R or C (centre). min/max: hardware-safe range.
axes:
  - {id: 1,  name: upper_lid_L,            au: AU43, au_below_neutral: AU5, side: L, neutral: 86,  min: 0, max: 255}
  - {id: 2,  name: upper_lid_R,            au: AU43, au_below_neutral: AU5, side: R, neutral: 86,  min: 0, max: 255}
  - {id: 3,  name: eyeball_yaw_L,          au: null, side: L, neutral: 128, min: 0, max: 255}
  - {id: 4,  name: eyeball_yaw_R,          au: null, side: R, neutral: 128, min: 0, max: 255}
  - {id: 5,  name: eyeball_pitch,          au: null, side: C, neutral: 128, min: 0, max: 255}
  - {id: 6,  name: lower_lid_L,            au: AU7,  side: L, neutral: 0,   min: 0, max: 255}
  - {id: 7,  name: lower_lid_R,            au: AU7,  side: R, neutral: 0,   min: 0, max: 255}
  - {id: 8,  name: outer_brow_raiser_L,    au: AU2,  side: L, neutral: 0,   min: 0, max: 255}
  - {id: 9,  name: cheek_raiser_L,         au: AU6,  side: L, neutral: 0,   min: 0, max: 255}
  - {id: 10, name: inner_brow_raiser_L,    au: AU1,  side: L, neutral: 0,   min: 0, max: 255}
  - {id: 11, name: brow_lowerer_L,         au: AU4,  side: L, neutral: 0,   min: 0, max: 255}
  - {id: 12, name: outer_brow_raiser_R,    au: AU2,  side: R, neutral: 0,   min: 0, max: 255}
  - {id: 13, name: cheek_raiser_R,         au: AU6,  side: R, neutral: 0,   min: 0, max: 255}
  - {id: 14, name: inner_brow_raiser_R,    au: AU1,  side: R, neutral: 0,   min: 0, max: 255}
  - {id: 15, name: brow_lowerer_R,         au: AU4,  side: R, neutral: 0,   min: 0, max: 255}
  - {id: 16, name: cheek_puller_L,         au: AU12, side: L, neutral: 0,   min: 0, max: 255}
  - {id: 17, name: cheek_puller_R,         au: AU12, side: R, neutral: 0,   min: 0, max: 255}
  - {id: 18, name: lip_corner_puller_L,    au: AU12, side: L, neutral: 0,   min: 0, max: 255}
  - {id: 19, name: lip_corner_depressor_L, au: AU15, side: L, neutral: 0,   min: 0, max: 255}
  - {id: 20, name: lip_stretcher_L,        au: AU20, side: L, neutral: 0,   min: 0, max: 255}
  - {id: 21, name: dimpler_L,              au: AU14, side: L, neutral: 0,   min: 0, max: 255}
  - {id: 22, name: lip_corner_puller_R,    au: AU12, side: R, neutral: 0,   min: 0, max: 255}
  - {id: 23, name: lip_corner_depressor_R, au: AU15, side: R, neutral: 0,   min: 0, max: 255}
  - {id: 24, name: lip_stretcher_R,        au: AU20, side: R, neutral: 0,   min: 0, max: 255}
  - {id: 25, name: dimpler_R,              au: AU14, side: R, neutral: 0,   min: 0, max: 255}
  - {id: 26, name: lip_pucker_L,           au: AU18, side: L, neutral: 0,   min: 0, max: 255}
  - {id: 27, name: lip_pucker_R,           au: AU18, side: R, neutral: 0,   min: 0, max: 255}
  - {id: 28, name: upper_lip_funneler,     au: AU25, side: C, neutral: 0,   min: 0, max: 255}
  - {id: 29, name: lower_lip_depressor,    au: AU16, side: C, neutral: 0,   min: 0, max: 255}
  - {id: 30, name: upper_lip_raiser,       au: AU10, side: C, neutral: 0,   min: 0, max: 255}
  # x31 appears only in the authors' vowel poses; its action is undocumented.
  - {id: 31, name: mouth_x31,              au: null, side: C, neutral: 0,   min: 0, max: 255}
  - {id: 32, name: jaw_drop,               au: AU26, side: C, neutral: 0,   min: 0, max: 255}
  - {id: 33, name: head_1,                 au: null, side: C, neutral: 128, min: 0, max: 255}
  - {id: 34, name: head_2,                 au: null, side: C, neutral: 128, min: 0, max: 255}
  - {id: 35, name: head_3,                 au: null, side: C, neutral: 122, min: 0, max: 255}

# [left, right]: the right axis copies the left one in the symmetric space.
mirrors:
  - [1, 2]
  - [3, 4]
  - [6, 7]
  - [8, 12]
  - [9, 13]
  - [10, 14]
  - [11, 15]
  - [16, 17]
  - [18, 22]
  - [19, 23]
  - [20, 24]
  - [21, 25]
  - [26, 27]

# Pull the same skin in opposite directions: never both above zero.
antagonists:
  - [8, 9]
  - [12, 13]
  - [18, 19]
  - [22, 23]

# The sum of these axes must stay at or below max (upper and lower lids
# would collide). The published rule names x1 + x6; the right eye is the
# same mechanism, so x2 + x7 gets the same limit.
linear_limits:
  - {axes: [1, 6], max: 300}
  - {axes: [2, 7], max: 300}

# Gaze and head are left out of the optimization (as in the paper).
fixed: [3, 4, 5, 33, 34, 35]
# The axes that move the whole head. All fixed: the face stays where it is at
# neutral, so a run locks the face box found there (~face_lock auto).
head_axes: [33, 34, 35]

# Units per second an axis may move, enforced by robot_bridge on every move
# whatever duration a caller asks for (a shorter one is stretched). The
# authors move in 20 steps 25-50 ms apart: 0.5-1 s for a move; a full swing
# (255 units) in the fastest of those, 0.5 s, is 510 units/s.
speed_limits: {default: 510}

# How far (units) a measured position may be from its target and count as
# arrived. Potentiometer noise on the stub is ~1 unit; 10 is 4% of the range.
arrival_tolerance: {default: 10}

# Parameter spaces for the optimizer. Bounds narrower than the axis range
# are search bounds, not safety bounds (the human-coded prototypes use the
# full range): lower lids 0..140 and jaw 0..110, as in the authors' code.
spaces:
  symmetric:
    description: the paper's 14 optimized axes, right side mirrors left
    axes: [1, 6, 8, 9, 10, 11, 16, 18, 19, 20, 28, 29, 30, 32]
    mirror: true
  asymmetric:
    description: every facial axis its own dimension
    axes: [1, 2, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 32]
    mirror: false
search_bounds:
  6: [0, 140]
  7: [0, 140]
  32: [0, 110]

# How to talk to the robot's own controller (robot_bridge's output side).
controller:
  protocol: nikola_json        # nikola_json | actuator_command | uint8_multi_array
  command_topic: rc/command
  feedback: true               # PotentioVals on return_topic: arrival is measured
  return_topic: rc/return
  output_rate: 25              # Hz: one step every 40 ms while moving (published: 25-50 ms)
  move_duration: 0.8           # s, default when a command says 0 (20 steps)
  max_move_duration: 30        # s: a longer request is refused
  easing: linear               # linear | smooth
  feedback_timeout: 0.5        # s without PotentioVals: the feedback is stale
  arrival_timeout: 2.0         # s after the last step for every axis to be within tolerance
  handover_threshold: 10       # units: an antagonist pair's outgoing actuator must measure <= this before the other starts
  handover_timeout: 2.0        # s: a hand-over still waiting for that reading after this is a fault
