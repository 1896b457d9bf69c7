"""Run the tests against the package just built (build/python, or $HEALDEM_BUILD_DIR/python for
another build such as tests/sanitize.sh's) unless HEALDEM_TEST_INSTALLED=1."""
import os
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("HEALDEM_BUILD_DIR", ROOT / "build")) / "python"
if os.environ.get("HEALDEM_TEST_INSTALLED") != "1" and (BUILD / "healdem").is_dir():
    sys.path.insert(0, str(BUILD))
