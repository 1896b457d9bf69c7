"""The command line: the same functions as the Python API.

    /usr/bin/python3 -m healdem prepare --out DIR [--n 1728] [--seed 1] [--threads T] [--<parameter> ...]
    /usr/bin/python3 -m healdem compress --tablet DIR --out RUN [--tau-cos 320] [--strain 0.05]
                                         [--healing none|local|preemptive] [--alpha 0.9] [--tau-d 0.004]
                                         [--k-sh 5] [--dt ...] [--threads T]

Rerunning either with the same arguments resumes an interrupted run. Bad arguments, a missing,
unfinished, corrupt or foreign tablet: one line on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from .compression import CompressionParams, compress
from .tablet import TabletParams, prepare


def _add_params(parser, cls, skip=()):
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        kind = {"int": int, "float": float, "str": str}[f.type if isinstance(f.type, str) else f.type.__name__]
        parser.add_argument("--" + f.name.replace("_", "-"), dest=f.name, type=kind, default=f.default,
                            metavar=f.name.upper(), help=f"{f.metadata.get('doc', '')} (default: {f.default})")


def _add_run_options(parser):
    parser.add_argument("--threads", type=int, default=1, metavar="T",
                        help="threads (the result is the same for any count) (default: 1)")
    parser.add_argument("--checkpoint-s", type=float, default=300, metavar="S",
                        help="wall-clock seconds between checkpoints, 0: at every check (default: 300)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m healdem", description="healdem: self-healing tablets "
                                     "(Herbst & Luding 2008). Units: mm, mg, µs; stress and pressure 1e9 Pa.")
    sub = parser.add_subparsers(dest="command", required=True)
    pre = sub.add_parser("prepare", help="prepare a tablet (the paper's four steps)",
                         description="Prepare a tablet in DIR: DIR/tablet.hdem, one state per stage, DIR/stages.csv. "
                                     "Rerunning the same command resumes.")
    pre.add_argument("--out", required=True, metavar="DIR", help="the tablet folder")
    _add_run_options(pre)
    _add_params(pre, TabletParams)
    com = sub.add_parser("compress", help="compress a tablet (unconfined, uni-axial), with or without healing",
                         description="Compress the tablet of DIR into the results folder RUN (params.json, "
                                     "series.csv, summary.json, stress_strain.png). Rerunning resumes.")
    com.add_argument("--tablet", required=True, metavar="DIR", help="a tablet folder written by prepare")
    com.add_argument("--out", required=True, metavar="RUN", help="the results folder")
    _add_run_options(com)
    com.add_argument("--vtk", dest="vtk_every", type=int, default=0, metavar="EVERY",
                     help="VTK snapshots (ParaView) every EVERY steps into RUN/vtk/, 0: none (default: 0)")
    _add_params(com, CompressionParams)
    args = vars(parser.parse_args(argv))
    command = args.pop("command")
    started = time.monotonic()
    try:
        if command == "prepare":
            out = args.pop("out")
            stages = prepare(out, **args)
            last = stages.iloc[-1]
            print(f"healdem prepare: tablet in {out}/tablet.hdem: N = {args['n']}, nu = {last.volume_fraction:.4f}, "
                  f"C = {last.coordination:.3f}, box {last.lx:.4f} x {last.ly:.4f} x {last.lz:.4f} mm "
                  f"({time.monotonic() - started:.0f} s)")
        else:
            tablet, out = args.pop("tablet"), args.pop("out")
            _, s = compress(tablet, out, **args)
            print(f"healdem compress: {out}: sigma_max/sigma0 = {s['sigma_max_over_sigma0']:.5g} at strain "
                  f"{s['strain_at_peak']:.4f}, elastic slope {s['elastic_slope']:.4g}, xi_max = {s['xi_max']:.3f}, "
                  f"{s['healing_events']} healing events, {s['steps']} steps in {s['wall_clock_s']:.0f} s")
    except (ValueError, RuntimeError, TypeError, OSError) as e:
        print(f"healdem {command}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"healdem {command}: interrupted; rerun the same command to resume",
              file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
