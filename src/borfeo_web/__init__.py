"""borfeo's web pieces: plain Python and aiohttp, no rospy.

`access` decides who may talk to a server (ROS 1 itself has no authentication:
anyone who reaches the console could move the face, so a bind beyond the
loopback needs a token); `server` runs an aiohttp application in a background
thread next to a node's own threads. The console (`console`: its pages and
JSON API; `state`: what it shows; `rundir`: the trial records it reads from
the run directory) and the rating study (`study`, `study_store`) build on
these two.
"""
