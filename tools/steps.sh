# Step reporting for the set-up scripts (sourced; set SETUP_NAME and VENV first):
# every step names itself, and a failure says which step it was.
STEP=""
# A command run at exit, however the script ends: what a failed or interrupted
# set-up must not leave behind (a background install still running).
SETUP_CLEANUP=""
trap 'rc=$?; if [ $rc -ne 0 ]; then echo "$SETUP_NAME: FAILED at step \"$STEP\" (exit $rc); see the output above" >&2; fi; eval "$SETUP_CLEANUP"' EXIT
step() { STEP="$1"; echo "$SETUP_NAME: $1"; }
# pip warns about every package folder missing from the local indexes; that noise hides real errors.
quiet_pip() { "$VENV/bin/pip" "$@" 2> >(grep -v -E "is ignored: it is neither a file nor a directory" >&2); }
