#!/usr/bin/env bash
# Every test: catkin_lint, then what `catkin_make run_tests` runs (pytest on the
# core, every rostest, every launch file check); the verdict is catkin_test_results,
# since the test targets themselves exit 0 when tests fail.
set -uo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$REPO/tools/env.sh"
WS="$BORFEO_WS"
RESULTS="$WS/build/test_results"

status=0
failed_steps=()
fail() { echo "$1: FAILED"; failed_steps+=("$1"); status=1; }
echo "== catkin_lint"
catkin_lint -W2 --strict "$WS/src/borfeo" || fail "catkin_lint"

rm -rf "$RESULTS"
mkdir -p "$RESULTS/borfeo"   # the test targets below add to it; none clears it (run_tests would)
# Noetic (Python 3.8) without a Noetic machine: vermin -t=3.8- over the code,
# and requirements-noetic*.txt resolved for cp38 manylinux wheels (needs the
# package registry; about a minute, most of it waiting on the network, so it
# runs beside the catkin tests). See test/noetic/test_python38.py.
echo "== Noetic: Python 3.8 code check and requirements resolution (in the background, log below)"
NOETIC_LOG="$(mktemp /tmp/borfeo-noetic.XXXXXX)"
"$BORFEO_VENV/bin/python" -m pytest "$REPO/test/noetic" -q -p no:cacheprovider \
  --junitxml="$RESULTS/borfeo/pytest-noetic.xml" >"$NOETIC_LOG" 2>&1 &
noetic_pid=$!

# What `catkin_make run_tests` runs, in two streams: the rostests and launch checks, which mostly
# wait on real-time ROS traffic, and beside them the core's pytest (CPU-bound, two workers) at a
# lower priority, so it takes the cores the rostests leave idle and their timing stays theirs.
echo "== catkin_make tests (build)"
(cd "$WS" && catkin_make tests -j1) || fail "catkin_make tests (build)"
CORE_LOG="$(mktemp /tmp/borfeo-pytest-core.XXXXXX)"
echo "== pytest on the core (beside the rostests, at nice 10; its log follows them)"
(cd "$WS/build" && nice -n 10 make run_tests_borfeo_pytest) >"$CORE_LOG" 2>&1 &
core_pid=$!
echo "== rostests and launch checks"
(cd "$WS/build" && make run_tests_borfeo_rostest run_tests_borfeo_roslaunch-check) || fail "rostests (make)"
wait "$core_pid" || fail "pytest on the core (make)"
echo "== pytest on the core (log)"
grep -v -E '^(\[ *[0-9]+%\]|Scanning dependencies|Built target)' "$CORE_LOG"
rm -f "$CORE_LOG"

# The optional py-feat backend runs in its own venv (torch 2.14.1 + torchvision,
# ~6 GB); BORFEO_SKIP_PYFEAT=1 leaves it out of a quick local run.
if [ "${BORFEO_SKIP_PYFEAT:-0}" != 1 ]; then
  echo "== py-feat backend (its own venv, .venv-pyfeat)"
  if ! bash "$REPO/tools/setup_pyfeat.sh"; then
    fail "py-feat set-up"
  elif ! BORFEO_REQUIRE_PYFEAT=1 "${BORFEO_PYFEAT_VENV:-$REPO/.venv-pyfeat}/bin/python" -m pytest \
      "$REPO/test/pyfeat" -q -p no:cacheprovider --junitxml="$RESULTS/borfeo/pytest-pyfeat.xml"; then
    fail "py-feat tests"
  fi
fi

echo "== Noetic: Python 3.8 code check and requirements resolution (started before the catkin tests)"
wait "$noetic_pid" || fail "Noetic checks"
cat "$NOETIC_LOG"
rm -f "$NOETIC_LOG"
[ -f "$RESULTS/borfeo/pytest-noetic.xml" ] || fail "Noetic checks (no results file)"

# The Python linter (ruff.toml): src/, test/, tools/, benchmarks/, and nodes/ and scripts/
# by name (no .py extension). Its verdict reaches the summary as a JUnit file.
echo "== ruff"
linted='src test tools benchmarks nodes/* scripts/*'   # expanded (globs too) inside $REPO
# shellcheck disable=SC2086
(cd "$REPO" && "$BORFEO_VENV/bin/ruff" check $linted) || fail "ruff"
# shellcheck disable=SC2086
(cd "$REPO" && "$BORFEO_VENV/bin/ruff" check --exit-zero --output-format=junit -o "$RESULTS/borfeo/ruff.xml" $linted)

echo "== catkin_test_results"
summary="$(catkin_test_results --verbose "$RESULTS" 2>&1)"; rc=$?
echo "$summary" | grep -v -E '^(Skipping|Ignoring)' | tail -40
[ $rc -eq 0 ] || fail "catkin_test_results"

line="$(echo "$summary" | grep -E '^Summary:' | tail -1)"
total=$(echo "$line" | sed -n 's/.*Summary: \([0-9]*\) tests.*/\1/p')
errors=$(echo "$line" | sed -n 's/.* \([0-9]*\) errors.*/\1/p')
failures=$(echo "$line" | sed -n 's/.* \([0-9]*\) failures.*/\1/p')
skipped=$(echo "$line" | sed -n 's/.* \([0-9]*\) skipped.*/\1/p')
total=${total:-0}; errors=${errors:-0}; failures=${failures:-0}; skipped=${skipped:-0}
if [ "$total" -eq 0 ]; then fail "no test ran"; fi
failed=$((errors + failures))
[ ${#failed_steps[@]} -eq 0 ] || echo "failed steps: ${failed_steps[*]}"
echo "tests: $((total - failed - skipped)) passed, $failed failed, $skipped skipped"
exit $status
