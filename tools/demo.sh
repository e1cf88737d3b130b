#!/usr/bin/env bash
# The main job on the simulated robot: optimize one emotion with a short budget.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$REPO/tools/env.sh"
EMOTION="${1:-sadness}"
TRIALS="${2:-20}"
exec roslaunch borfeo optimize.launch emotion:="$EMOTION" n_trials:="$TRIALS" \
  runs_root:="${BORFEO_RUNS_ROOT:-$REPO/runs}"
