#!/usr/bin/env bash
# The main job on the simulated robot: optimize one emotion with a short
# budget; the run writes its report into its directory.
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
EMOTION="${1:-sadness}"
TRIALS="${2:-30}"
RUNS="${BORFEO_RUNS_ROOT:-$BORFEO_REPO/runs}"
roslaunch borfeo optimize.launch emotion:="$EMOTION" n_trials:="$TRIALS" runs_root:="$RUNS"
RUN="$(ls -dt "$RUNS/${EMOTION}"_* 2>/dev/null | head -1)"
if [ -z "$RUN" ] || [ ! -f "$RUN/outcome.yaml" ]; then
  echo "demo: the run did not start (see the messages above)" >&2
  exit 1
fi
# The run writes its own report and says how it ended (outcome.yaml); roslaunch exits 0 either way.
echo "demo: the run is in $RUN; its report: $RUN/report/index.html"
sed -n 's/^outcome: /demo: outcome: /p; s/^message: /demo: /p' "$RUN/outcome.yaml"
exit "$(sed -n 's/^exit_status: //p' "$RUN/outcome.yaml")"
