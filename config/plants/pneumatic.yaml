# A pneumatic face as the simulated Nikola's plant (sim_nikola ~plant_file, the default;
# docs/simface.md, "The plant model"). Nikola's own figures are not published beyond its
# moves: the authors step between poses in 20 steps 25-50 ms apart, 0.5-1 s a move, which
# a muscle that lags by a fifth of a second follows and settles after. The values below are
# chosen to be of that size and to differ between axes, as two muscles and two
# potentiometers never match; they are not measurements of Nikola.
# Per-axis entries (1-based ids, as in config/nikola.yaml) override `default`.
description: pneumatic face, lag, dead time, stiction, hysteresis, own potentiometer scale
default:
  tau: 0.18          # s: a muscle fills through a valve and a tube; settles in ~0.7 s, within a 0.5-1 s move's pace
  dead_time: 0.04    # s: the air takes this long through the tube before the muscle moves
  deadband: 2.5      # units: stiction of the skin and the muscle's sleeve, ~1% of the range
  hysteresis: 5.0    # units: a rubber muscle rests a little lower going up than coming down
  gain: 0.92         # potentiometer units per command unit (overridden per axis: each pot its own scale)
  offset: 12         # units the potentiometer reads at position 0 (overridden per axis)
  noise: 1.5         # units (std): an 8-bit potentiometer on a long cable, a little noisier than the ideal stub
  outlier_rate: 0.002  # one reading in 500 is a spike (a contact bounce, an electrical glitch)
drift:
  amplitude: 0.02    # the supply pressure wanders by 2%, so the travel does too
  period: 90         # s: a compressor's cycle
# Each axis: its own lag (lids are small and light, the jaw, cheeks and head heavy), dead time
# (bigger muscles take more air before they move), and potentiometer gain and offset (chosen so
# that offset + gain * 255 stays within 255: the reading never saturates at the top).
axes:
  1:  {tau: 0.12, dead_time: 0.03, deadband: 2.0, hysteresis: 4.0, gain: 0.95, offset: 11}   # upper lid L: small, light
  2:  {tau: 0.13, dead_time: 0.03, deadband: 2.0, hysteresis: 4.0, gain: 0.93, offset: 14}   # upper lid R
  3:  {tau: 0.13, dead_time: 0.03, deadband: 2.0, hysteresis: 4.0, gain: 0.90, offset: 18}   # eyeball yaw L: a light eye
  4:  {tau: 0.12, dead_time: 0.03, deadband: 2.0, hysteresis: 4.0, gain: 0.91, offset: 16}   # eyeball yaw R
  5:  {tau: 0.14, dead_time: 0.03, deadband: 2.0, hysteresis: 4.0, gain: 0.88, offset: 20}   # eyeball pitch: both eyes
  6:  {tau: 0.13, dead_time: 0.035, hysteresis: 4.5, gain: 0.94, offset: 9}                  # lower lid L
  7:  {tau: 0.14, dead_time: 0.035, hysteresis: 4.5, gain: 0.92, offset: 13}                 # lower lid R
  8:  {tau: 0.15, dead_time: 0.035, gain: 0.96, offset: 7}                                   # outer brow L: thin skin
  9:  {tau: 0.20, dead_time: 0.045, hysteresis: 5.5, gain: 0.89, offset: 19}                 # cheek raiser L: thick skin
  10: {tau: 0.15, dead_time: 0.035, gain: 0.93, offset: 12}                                  # inner brow L
  11: {tau: 0.16, dead_time: 0.04, gain: 0.90, offset: 15}                                   # brow lowerer L
  12: {tau: 0.16, dead_time: 0.035, gain: 0.95, offset: 8}                                   # outer brow R
  13: {tau: 0.21, dead_time: 0.045, hysteresis: 5.5, gain: 0.87, offset: 20}                 # cheek raiser R
  14: {tau: 0.14, dead_time: 0.035, gain: 0.92, offset: 17}                                  # inner brow R
  15: {tau: 0.17, dead_time: 0.04, gain: 0.94, offset: 10}                                   # brow lowerer R
  16: {tau: 0.22, dead_time: 0.05, deadband: 3.0, hysteresis: 6.0, gain: 0.86, offset: 18}   # cheek puller L: a long muscle
  17: {tau: 0.23, dead_time: 0.05, deadband: 3.0, hysteresis: 6.0, gain: 0.88, offset: 16}   # cheek puller R
  18: {tau: 0.19, dead_time: 0.045, gain: 0.91, offset: 14}                                  # lip corner puller L
  19: {tau: 0.18, dead_time: 0.045, gain: 0.97, offset: 6}                                   # lip corner depressor L
  20: {tau: 0.20, dead_time: 0.045, gain: 0.90, offset: 20}                                  # lip stretcher L
  21: {tau: 0.18, dead_time: 0.04, gain: 0.93, offset: 9}                                    # dimpler L
  22: {tau: 0.20, dead_time: 0.045, gain: 0.89, offset: 12}                                  # lip corner puller R
  23: {tau: 0.19, dead_time: 0.045, gain: 0.95, offset: 10}                                  # lip corner depressor R
  24: {tau: 0.19, dead_time: 0.045, gain: 0.92, offset: 18}                                  # lip stretcher R
  25: {tau: 0.17, dead_time: 0.04, gain: 0.87, offset: 15}                                   # dimpler R
  26: {tau: 0.17, dead_time: 0.04, gain: 0.94, offset: 7}                                    # lip pucker L
  27: {tau: 0.18, dead_time: 0.04, gain: 0.90, offset: 11}                                   # lip pucker R
  28: {tau: 0.18, dead_time: 0.045, gain: 0.96, offset: 8}                                   # upper lip funneler
  29: {tau: 0.21, dead_time: 0.05, hysteresis: 5.5, gain: 0.88, offset: 19}                  # lower lip depressor
  30: {tau: 0.17, dead_time: 0.045, gain: 0.91, offset: 10}                                  # upper lip raiser
  31: {tau: 0.18, dead_time: 0.045, gain: 0.93, offset: 15}                                  # mouth x31
  32: {tau: 0.25, dead_time: 0.05, deadband: 3.0, hysteresis: 6.0, gain: 0.85, offset: 20}   # jaw: the heaviest part of the face
  33: {tau: 0.24, dead_time: 0.06, deadband: 3.0, hysteresis: 6.0, gain: 0.95, offset: 6}    # head 1: moves the head's mass
  34: {tau: 0.25, dead_time: 0.06, deadband: 3.0, hysteresis: 6.0, gain: 0.92, offset: 13}   # head 2
  35: {tau: 0.23, dead_time: 0.06, deadband: 3.0, hysteresis: 6.0, gain: 0.89, offset: 17}   # head 3
