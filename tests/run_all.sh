#!/usr/bin/env bash
# Every test: the C++ unit tests (ctest) and the Python tests (pytest, with Debian's Python).
# Expects scripts/setup.sh to have built and installed healdem.
set -euo pipefail
cd "$(dirname "$0")/.."
ctest --test-dir build --output-on-failure
/usr/bin/python3 -m pytest -q tests/python
