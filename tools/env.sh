# Source this (bash) to get borfeo's environment: the built workspace, the
# venv's Python first on PATH, and ROS logs kept inside the repository.
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/paths.sh"
# ROS's setup scripts read unset variables: allow it while they run.
case $- in *u*) _borfeo_nounset=1; set +u ;; *) _borfeo_nounset= ;; esac
# shellcheck disable=SC1091
source "$BORFEO_WS/devel/setup.bash"
[ -n "$_borfeo_nounset" ] && set -u
unset _borfeo_nounset
export PATH="$BORFEO_VENV/bin:$PATH"
export ROS_HOME="${ROS_HOME:-$BORFEO_REPO/.cache/ros}"
export PYTHONDONTWRITEBYTECODE=1
mkdir -p "$ROS_HOME"
