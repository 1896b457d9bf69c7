"""healdem is installed for Debian's /usr/bin/python3 and importable inside YADE (`yade -x`)."""
import hashlib
import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLEAN_ENV = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}


def digest(path):
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def installed_module_path():
    out = subprocess.run(
        ["/usr/bin/python3", "-c", "import healdem._healdem as m; print(m.__file__)"],
        cwd="/", env=CLEAN_ENV, capture_output=True, text=True, check=False,
    )
    assert out.returncode == 0, f"/usr/bin/python3 cannot import healdem: {out.stderr.strip()}"
    return pathlib.Path(out.stdout.strip())


@pytest.mark.skipif("HEALDEM_BUILD_DIR" in os.environ, reason="tests run against another build than the installed one")
def test_debian_python_imports_the_freshly_installed_package():
    installed = installed_module_path().parent
    assert "dist-packages" in str(installed)
    built = ROOT / "build" / "python" / "healdem"
    for f in built.glob("*"):
        if f.is_file():
            twin = installed / f.name
            assert twin.exists() and digest(twin) == digest(f), f"installed {f.name} is stale: run cmake --install build"


def test_yade_script_imports_healdem():
    yade = shutil.which("yade")
    assert yade, "Debian's yade is a dependency of healdem (scripts/setup.sh installs it)"
    out = subprocess.run(
        [yade, "-n", "-x", str(ROOT / "tests" / "python" / "yade_script.py")],
        cwd="/tmp", env=CLEAN_ENV, capture_output=True, text=True, timeout=300, check=False,
    )
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("HEALDEM_IN_YADE")]
    assert out.returncode == 0 and lines, f"yade failed:\n{out.stdout}\n{out.stderr}"
    # e = sqrt(k1/k*) for the paper's material, independent of the engine (see test_restitution).
    e = float(lines[0].split("e=")[1].split()[0])
    k1, k2, ds = 2.5, 5.0, 2 * 0.05 * 0.005
    m12 = 2 * 4 / 3 * 3.141592653589793 * 0.005**3 / 2
    dm = 0.5 * (m12 / k1) ** 0.5
    assert e == pytest.approx((k1 / (k1 + (k2 - k1) * dm / ds)) ** 0.5, rel=1e-4)
