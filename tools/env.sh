# Source this (bash) to get borfeo's environment: the built workspace, the
# venv's Python first on PATH, and ROS logs kept inside the repository.
_borfeo_repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PATH="$(printf '%s' "$PATH" | tr ':' '\n' | grep -v -E '/\.pyenv/(shims|bin|plugins)' | paste -sd: -)"
# shellcheck disable=SC1091
source "${BORFEO_WS:-$_borfeo_repo/.ws}/devel/setup.bash"
export PATH="${BORFEO_VENV:-$_borfeo_repo/.venv}/bin:$PATH"
export ROS_HOME="${ROS_HOME:-$_borfeo_repo/.cache/ros}"
export PYTHONDONTWRITEBYTECODE=1
mkdir -p "$ROS_HOME"
unset _borfeo_repo
