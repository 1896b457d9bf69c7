"""Run a yade-batch sweep and check every job (yade-batch itself exits 0 even when jobs fail).

    /usr/bin/python3 scripts/yade/run_batch.py [--table scripts/yade/heal_sweep.table] [--out batch_out] [-j 2]

Runs ``yade-batch --job-threads 1 -j J --log @.log TABLE scripts/yade/batch_heal.py`` in <out>
(logs <out>/<description>.log: a log format with a path in it makes yade-batch 2023.02a hang), then reads each table line's log: a job passed when its log ends with the
HEALDEM_BATCH_JOB_OK line and its <description>.json exists. Prints one line per job, writes
<out>/sweep.csv (the passed jobs' results) and <out>/failures.txt, and exits 1 if any job failed
(2 if yade-batch itself failed).
"""
from __future__ import annotations

import argparse
import json
import pathlib
import re
import shutil
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
MARK = "HEALDEM_BATCH_JOB_OK"


def descriptions(table):
    """The description column of a yade-batch table, in line order (comments and blanks skipped)."""
    lines = [ln.split() for ln in pathlib.Path(table).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    header = lines[0]
    if "description" not in header:
        raise ValueError(f"{table}: needs a 'description' column (it names each job's log and result)")
    k = header.index("description")
    return [row[k] for row in lines[1:]]


def check(out, names):
    """[(description, ok, why or result)] from the jobs' logs and results in ``out``."""
    report = []
    for name in names:
        logs = [out / f"{name}.log"] if (out / f"{name}.log").exists() else []
        if not logs:
            report.append((name, False, "no log: the job did not start"))
            continue
        text = logs[0].read_text(errors="replace")
        last = [ln for ln in text.splitlines() if ln.startswith(MARK)]
        result = out / f"{name}.json"
        if not last or not result.exists():
            lines = [ln for ln in text.splitlines() if ln.strip()]
            errors = [ln for ln in lines if re.match(r"^[\w.]*(Error|Exception)\b", ln)]
            why = (errors or lines or ["(empty log)"])[-1]
            report.append((name, False, f"failed: {why[:200]} (log {logs[0].name})"))
        else:
            report.append((name, True, json.loads(result.read_text())))
    return report


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--table", default=str(HERE / "heal_sweep.table"))
    ap.add_argument("--out", default="batch_out", help="folder of the logs and results")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="jobs at a time")
    ap.add_argument("--timeout", type=float, default=24 * 3600, help="give up on yade-batch after this [s]")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    names = descriptions(args.table)
    batch = shutil.which("yade-batch")
    if batch is None:
        sys.exit("yade-batch is not installed (Debian's yade package has it; scripts/setup.sh installs yade)")
    r = subprocess.run([batch, "--job-threads", "1", "-j", str(args.jobs), "--log", "@.log",
                        str(pathlib.Path(args.table).resolve()), str(HERE / "batch_heal.py")],
                       cwd=out, capture_output=True, text=True, timeout=args.timeout)
    (out / "yade-batch.log").write_text(r.stdout + r.stderr)
    if r.returncode != 0:
        print(f"yade-batch failed ({r.returncode}); see {out / 'yade-batch.log'}")
        return 2
    report = check(out, names)
    rows = [res for _, ok, res in report if ok]
    if rows:
        import pandas as pd

        pd.DataFrame(rows).to_csv(out / "sweep.csv", index=False)
    failures = [(n, why) for n, ok, why in report if not ok]
    (out / "failures.txt").write_text("".join(f"{n}: {why}\n" for n, why in failures))
    for n, ok, res in report:
        print(f"{'ok    ' if ok else 'FAILED'} {n}: " + (f"sigma_max/sigma0 = {res['sigma_max_over_sigma0']:.4g}, "
                                                        f"healed {res['healed_particles']}" if ok else res))
    print(f"{len(names) - len(failures)} of {len(names)} jobs passed" + (f"; failed: {', '.join(n for n, _ in failures)}"
                                                                          if failures else ""))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
