# Where borfeo's set-up puts things (sourced by setup.sh and env.sh).
# The catkin workspace lives outside the repository: a workspace inside the
# package it builds would make rosrun's search loop through itself.
BORFEO_REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BORFEO_VENV="${BORFEO_VENV:-$BORFEO_REPO/.venv}"
_borfeo_id="$(basename "$BORFEO_REPO")-$(printf '%s' "$BORFEO_REPO" | sha256sum | cut -c1-8)"
BORFEO_WS="${BORFEO_WS:-${XDG_CACHE_HOME:-$HOME/.cache}/borfeo/ws-$_borfeo_id}"
unset _borfeo_id
export BORFEO_REPO BORFEO_VENV BORFEO_WS
# pyenv's shims would hand catkin, the venvs and the nodes the wrong interpreter.
PATH="$(printf '%s' "$PATH" | tr ':' '\n' | grep -v -E '/\.pyenv/(shims|bin|plugins)' | paste -sd: -)"
export PATH
