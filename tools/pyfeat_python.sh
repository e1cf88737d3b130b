#!/usr/bin/env bash
# The py-feat venv's interpreter, as roslaunch's launch-prefix of scorer_node:
# with backend:=pyfeat, scorer.launch runs `bash tools/pyfeat_python.sh <scorer_node> ...`,
# since the main venv lacks py-feat's dependencies (torchvision, timm, ...).
# The venv: $BORFEO_PYFEAT_VENV, else .venv-pyfeat in this repository, made by
# tools/setup_pyfeat.sh. A missing or unfinished venv is told, with what to run.
set -eu
REPO="$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.." && pwd)"
VENV="${BORFEO_PYFEAT_VENV:-$REPO/.venv-pyfeat}"
if [ ! -x "$VENV/bin/python3" ]; then
  problem="there is no py-feat venv at $VENV"
elif [ ! -f "$VENV/.borfeo-pyfeat-requirements" ]; then
  problem="the py-feat venv at $VENV is unfinished (tools/setup_pyfeat.sh did not complete)"
else
  exec "$VENV/bin/python3" "$@"
fi
cat >&2 <<MSG
borfeo: backend pyfeat runs scorer_node with the py-feat venv's Python, and $problem.
  Make it (once; a few minutes, ~6 GB):  bash $REPO/tools/setup_pyfeat.sh
  (BORFEO_PYFEAT_VENV=/some/dir puts it elsewhere, for both commands.)
  Or: backend:=minixception (the default scorer, no extra venv), or python:=/path/to/bin/python
  for an interpreter that has py-feat 2.1.5 and its dependencies.
MSG
exit 2
