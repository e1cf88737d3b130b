"""The range of one actuator command, shared by the robot file's checks and the safety rules.

A leaf module (it imports nothing of borfeo_ros), so that robot.py can
import safety.py and safety.py these constants without a cycle.
"""

ACTUATOR_MIN = 0
ACTUATOR_MAX = 255
