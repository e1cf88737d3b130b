#!/usr/bin/env bash
# OPTIONAL, idempotent: the venv for borfeo's `pyfeat` scoring backend and its
# test (test/pyfeat). A SEPARATE venv, .venv-pyfeat (override: BORFEO_PYFEAT_VENV),
# made with `/usr/bin/python3 -m venv --system-site-packages`, holding
# requirements-pyfeat.txt (torch 2.14.1 + torchvision 0.29.1 and what py-feat's
# Detectorv1 imports) and py-feat itself (--no-deps, pin from
# requirements-nodeps.txt). The main .venv is not touched.
#
# First run: a few minutes and ~6 GB (torch's CUDA wheels). A second run only
# checks (a hash stamp of the requirement pins, plus find_spec of the modules
# the backend needs: well under a second).
#
#   bash tools/setup_pyfeat.sh
#   BORFEO_REQUIRE_PYFEAT=1 .venv-pyfeat/bin/python -m pytest test/pyfeat -q -p no:cacheprovider
set -euo pipefail

# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/paths.sh"
REPO="$BORFEO_REPO"
VENV="${BORFEO_PYFEAT_VENV:-$REPO/.venv-pyfeat}"
PY=/usr/bin/python3
REQ="$REPO/requirements-pyfeat.txt"
SETUP_NAME=setup_pyfeat
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/steps.sh"

step "inputs ($REQ, py-feat pin in requirements-nodeps.txt)"
[ -x "$PY" ] || { echo "setup_pyfeat: $PY not found (Debian's python3 is expected)" >&2; exit 1; }
[ -f "$REQ" ] || { echo "setup_pyfeat: $REQ missing" >&2; exit 1; }
PYFEAT_PIN="$(grep -E '^py-feat==' "$REPO/requirements-nodeps.txt" || true)"
[ -n "$PYFEAT_PIN" ] || { echo "setup_pyfeat: no py-feat==<version> line in requirements-nodeps.txt" >&2; exit 1; }
for pin in "torch==2.14.1" "torchvision==0.29.1"; do
  grep -qx "$pin" "$REQ" || { echo "setup_pyfeat: $REQ must pin $pin (an unpinned torch pulls another build)" >&2; exit 1; }
done

step "Python venv ($VENV)"
if [ ! -x "$VENV/bin/python3" ] || ! grep -q "include-system-site-packages = true" "$VENV/pyvenv.cfg" 2>/dev/null \
   || ! "$VENV/bin/python3" -c "import sys" 2>/dev/null; then
  rm -rf "$VENV"
  "$PY" -m venv --system-site-packages "$VENV"
fi
[ -f "$VENV/.gitignore" ] || echo "*" > "$VENV/.gitignore"  # keeps the 6 GB out of git

STAMP="$VENV/.borfeo-pyfeat-requirements"
HASH="$( (cat "$REQ"; echo "$PYFEAT_PIN") | sha256sum | cut -d' ' -f1)"
# The modules the backend checks for (pyfeat_backend.REQUIRED_MODULES), found without importing anything.
check_modules() {
  PYTHONPATH="$REPO/src" "$VENV/bin/python3" -c '
import sys
from borfeo_ros.scoring.pyfeat_backend import missing_modules
absent = missing_modules()
if absent:
    sys.exit("missing: " + ", ".join(m for m, _ in absent))
'
}

if [ "$(cat "$STAMP" 2>/dev/null)" = "$HASH" ] && check_modules 2>/dev/null; then
  STEP=""
  echo "setup_pyfeat: ready (venv $VENV, up to date)"
  exit 0
fi
rm -f "$STAMP"

step "pip install -r requirements-pyfeat.txt (torch 2.14.1 + torchvision 0.29.1 and py-feat's imports; the long step)"
quiet_pip install -q --disable-pip-version-check -r "$REQ"

step "pip install --no-deps $PYFEAT_PIN"
quiet_pip install -q --disable-pip-version-check --no-deps "$PYFEAT_PIN"

step "check: versions, torchvision's compiled ops, from feat import Detectorv1, backend dependency check"
"$VENV/bin/python3" - "$PYFEAT_PIN" <<'EOF'
import sys
from importlib.metadata import version
import numpy, torch, torchvision
assert numpy.__version__ < "2", "numpy %s: must stay < 2" % numpy.__version__
assert torch.__version__.split("+")[0] == "2.14.1", "torch %s, expected 2.14.1" % torch.__version__
assert torchvision.__version__.split("+")[0] == "0.29.1", "torchvision %s" % torchvision.__version__
from torchvision.ops import nms  # fails with "torchvision::nms does not exist" on a mismatched torch
nms(torch.tensor([[0.0, 0.0, 1.0, 1.0]]), torch.tensor([1.0]), 0.5)
want = sys.argv[1].split("==")[1]
assert version("py-feat") == want, "py-feat %s, expected %s" % (version("py-feat"), want)
from feat import Detectorv1  # noqa: F401
print("setup_pyfeat: torch %s, torchvision %s, numpy %s, py-feat %s"
      % (torch.__version__, torchvision.__version__, numpy.__version__, version("py-feat")))
EOF
check_modules

echo "$HASH" > "$STAMP"
STEP=""
echo "setup_pyfeat: ready (venv $VENV, $(du -sh "$VENV" 2>/dev/null | cut -f1))"
