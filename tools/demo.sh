#!/usr/bin/env bash
# The main job on the simulated robot: optimize one emotion with a short
# budget, then write the run's report.
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
EMOTION="${1:-sadness}"
TRIALS="${2:-30}"
RUNS="${BORFEO_RUNS_ROOT:-$BORFEO_REPO/runs}"
roslaunch borfeo optimize.launch emotion:="$EMOTION" n_trials:="$TRIALS" runs_root:="$RUNS"
RUN="$(ls -dt "$RUNS/${EMOTION}"_* | head -1)"
rosrun borfeo report "$RUN" --out "$RUN/report"
echo "demo: the run is in $RUN; its report: $RUN/report/index.html"
