#!/usr/bin/env bash
# Every test: the C++ unit tests (ctest) and the Python tests (pytest, with Debian's Python).
# Expects scripts/setup.sh to have built and installed healdem. Prints each stage's wall time
# (and appends it to $HEALDEM_STAGE_TIMES when set: .ci/run's summary).
set -euo pipefail
cd "$(dirname "$0")/.."

STAGE_PREFIX=run_all
source tests/stage_time.sh

stage ctest ctest --test-dir build --output-on-failure
stage pytest /usr/bin/python3 -m pytest -q tests/python
