"""`rosrun borfeo self_model` with the running graph's runs root: the ROS half of
borfeo_ros.run.self_model_cli, which stays ROS-free.

Without --runs-root the command asks the ROS master for /borfeo/runs_root (what
optimize.launch and sim.launch set), with a short timeout, as `expressions` does."""

from borfeo_ros.run import self_model_cli

from .expressions_cli import graph_runs_root


def main(argv=None):
    """The command line, the runs root asked of the running graph when not given."""
    return self_model_cli.main(argv, graph_runs_root=graph_runs_root)
