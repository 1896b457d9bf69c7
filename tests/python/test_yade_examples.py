"""The examples of scripts/yade/ run at tiny size: a makeCloud sample compressed with healing
inside YADE, and a yade-batch sweep whose failed job is found in its log and reported."""
import os
import pathlib
import shutil
import subprocess
import sys

import pandas as pd
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PKG = str(pathlib.Path(os.environ.get("HEALDEM_BUILD_DIR", ROOT / "build")) / "python")
ENV = {**os.environ, "PYTHONPATH": PKG}
pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade is not installed")


def test_makecloud_sample_compressed_with_healing(tmp_path):
    r = subprocess.run([shutil.which("yade"), "-n", "-x", str(ROOT / "scripts" / "yade" / "pack_compress_heal.py"),
                        "--n", "27", "--strain", "0.01", "--pack-time", "1.0", "--out", str(tmp_path / "o")],
                       cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=300)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("HEALDEM_PACK_COMPRESS")]
    assert r.returncode == 0 and line, r.stdout[-2000:] + r.stderr[-2000:]
    fields = dict(kv.split("=") for kv in line[0].split()[1:])
    assert int(fields["n"]) == 27                        # makeCloud placed every sphere asked
    assert float(fields["strain"]) >= 0.01                # ran to the final strain
    assert float(fields["sigma_max/sigma0"]) > 0          # the sample carried load
    assert (tmp_path / "o" / "stress_strain.png").stat().st_size > 0
    # the twin-axis figure: both axes start at zero (their zeros on one line), the healed one ends at N
    stress_lo, stress_hi = map(float, fields["stress_axis"].split(","))
    healed_lo, healed_hi = map(float, fields["healed_axis"].split(","))
    assert stress_lo == 0 and healed_lo == 0 and healed_hi == 27
    assert stress_hi >= float(fields["sigma_max/sigma0"]) > 0
    data = (tmp_path / "o" / "series.txt").read_text().splitlines()
    assert data[0].startswith("#") and len(data) > 3      # yade.plot's data saved


def test_batch_sweep_reports_the_failed_job(tmp_path):
    table = tmp_path / "tiny.table"
    table.write_text("description alpha tau_d k_sh n strain pack_time\n"
                     "a0.9_k5 0.9 0.004 5.0 27 0.004 0.5\n"
                     "a0.5_k10 0.5 0.002 10.0 27 0.004 0.5\n"
                     "broken 0.9 0.004 -1.0 27 0.004 0.5\n")
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "yade" / "run_batch.py"), "--table", str(table),
                        "--out", str(tmp_path / "b"), "--timeout", "400"],
                       env=ENV, capture_output=True, text=True, timeout=500)
    assert r.returncode == 1, r.stdout + r.stderr        # yade-batch said 0; the check found the broken job
    assert "2 of 3 jobs passed; failed: broken" in r.stdout
    assert "k_sh = -1.0 is invalid" in (tmp_path / "b" / "failures.txt").read_text()
    sweep = pd.read_csv(tmp_path / "b" / "sweep.csv")
    assert list(sweep["description"]) == ["a0.9_k5", "a0.5_k10"]
    assert list(sweep["k_sh"]) == [5.0, 10.0] and list(sweep["alpha"]) == [0.9, 0.5]  # each job read its own line
