"""Reading the parameters every borfeo node shares."""

import os

import rospkg
import rospy

from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import RobotFileError, load_robot


def package_path(*parts):
    return os.path.join(rospkg.RosPack().get_path("borfeo"), *parts)


def resolve(path):
    """Absolute path; relative paths are taken from the borfeo package."""
    path = os.path.expanduser(os.path.expandvars(path))
    return path if os.path.isabs(path) else package_path(path)


def load_robot_param():
    """The robot model named by ~robot_file (default: Nikola); exits clearly on error."""
    path = resolve(rospy.get_param("~robot_file", "config/nikola.yaml"))
    try:
        return load_robot(path)
    except RobotFileError as e:
        rospy.logfatal(str(e))
        raise SystemExit(2)


def runs_root():
    """Where runs and the saved expression library live (kept out of ~/.ros,
    which rosclean purges)."""
    return resolve(rospy.get_param("~runs_root", rospy.get_param("/borfeo/runs_root", "~/borfeo_runs")))


def load_library(robot, root=None):
    """The robot's named poses (~expression_file, else the robot file's
    `expressions`) plus the optimized bests saved under `root` (default: the runs root)."""
    param = rospy.get_param("~expression_file", "")
    expression_file = resolve(param) if param else robot.expression_file
    saved = os.path.join(root or runs_root(), "expressions.yaml")
    return ExpressionLibrary(robot, expression_file, saved)
