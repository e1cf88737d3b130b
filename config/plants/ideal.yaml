# The ideal actuator of borfeo's earlier versions (sim_nikola ~plant_file, sim.launch plant:=):
# every axis a first-order lag with no dead time, stiction or hysteresis, and potentiometers
# that read the pose in command units with a little noise. For tests that want the face to
# do exactly what it is told; config/plants/pneumatic.yaml is the realistic default.
description: ideal actuator (first-order lag, readings in command units)
default:
  tau: 0.08      # s: the stub's lag since its first version
  noise: 1.0     # units (std): the stub's potentiometer noise since its first version
