#!/usr/bin/env bash
# Every test: the C++ unit tests (ctest) and the Python tests (pytest, with Debian's Python).
# Expects scripts/setup.sh to have built and installed healdem. Prints each stage's wall time
# (and appends it to $HEALDEM_STAGE_TIMES when set: .ci/run's summary).
set -euo pipefail
cd "$(dirname "$0")/.."

stage() {
  local name=$1 t0=$SECONDS rc=0
  shift
  "$@" || rc=$?
  local took=$((SECONDS - t0))
  printf 'run_all: %s took %d:%02d%s\n' "$name" $((took / 60)) $((took % 60)) "$( ((rc)) && echo " (exit $rc)")"
  [[ -z "${HEALDEM_STAGE_TIMES:-}" ]] || printf '%s\t%d\t%d\n' "$name" "$took" "$rc" >>"$HEALDEM_STAGE_TIMES"
  return "$rc"
}

stage ctest ctest --test-dir build --output-on-failure
stage pytest /usr/bin/python3 -m pytest -q tests/python
