"""The command line: the same functions as the Python API.

    /usr/bin/python3 -m healdem prepare --out DIR [--n 1728] [--seed 1] [--preset paper|quiet] [--threads T]
                                        [--<parameter> ...]
    /usr/bin/python3 -m healdem compress --tablet DIR --out RUN [--tau-cos 320] [--strain 0.05]
                                         [--healing none|local|preemptive] [--alpha 0.9] [--tau-d 0.004]
                                         [--k-sh 5] [--dt ...] [--energy] [--threads T] [--vtk EVERY]
    /usr/bin/python3 -m healdem sweep --out SWEEP (--tablet DIR | --prepare NAME=VALUE ...)
                                      [--grid NAME=V1,V2 ...] [--zip ...] [--table CSV] [--set NAME=VALUE]
                                      [--workers N] [--scheduler tcp://HOST:8786]

(`healdem ...` is the same.) Rerunning any of them with the same arguments resumes an interrupted
run. Bad arguments, a missing, unfinished, corrupt or foreign tablet: one line on stderr and exit
status 2; a sweep with failed runs: their folders on stderr and exit status 1.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from .compression import CompressionParams, compress
from .presets import PRESETS, TABLET_PRESETS, below
from .tablet import TabletParams, prepare


def _add_params(parser, cls, skip=()):
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        kind = {"int": int, "float": float, "str": str, "bool": bool}[f.type if isinstance(f.type, str) else f.type.__name__]
        if kind is bool:  # a switch: --energy
            parser.add_argument("--" + f.name.replace("_", "-"), dest=f.name, action="store_true", default=f.default,
                                help=f"{f.metadata.get('doc', '')} (default: off)")
            continue
        parser.add_argument("--" + f.name.replace("_", "-"), dest=f.name, type=kind, default=f.default,
                            metavar=f.name.upper(), help=f"{f.metadata.get('doc', '')} (default: {f.default})")


def _number(x) -> str:
    return "none (see log.txt)" if x is None else f"{x:.4g}"


def _add_preset(parser, presets=PRESETS, what="compression"):
    parser.add_argument("--preset", choices=list(presets), default="paper",
                        help=f"named {what} settings (doc/accuracy-cost.md); options given beside it win: "
                             + "; ".join(f"{k}: {v or 'the defaults'}" for k, v in presets.items()) + " (default: paper)")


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
    _add_preset(pre, TABLET_PRESETS, "preparation")
    _add_params(pre, TabletParams)
    com = sub.add_parser("compress", help="compress a tablet (unconfined, uni-axial), with or without healing",
                         description="Compress the tablet of DIR into the results folder RUN (params.json, "
                                     "series.csv, summary.json, stress_strain.png). Rerunning resumes.")
    com.add_argument("--tablet", required=True, metavar="DIR", help="a tablet folder written by prepare")
    com.add_argument("--out", required=True, metavar="RUN", help="the results folder")
    _add_run_options(com)
    com.add_argument("--vtk", dest="vtk_every", type=int, default=0, metavar="EVERY",
                     help="VTK snapshots (ParaView) every EVERY steps into RUN/vtk/, 0: none (default: 0)")
    _add_preset(com)
    _add_params(com, CompressionParams)
    swp = sub.add_parser("sweep", help="a sweep: many compressions (and their tablets), on local cores or Dask",
                         description="Run the compressions of a grid, zipped lists or a table of parameters (any "
                                     "tablet or compression parameter, named as in params.json) into SWEEP: one "
                                     "folder per run, SWEEP/sweep.csv one row per run. Rerunning resumes; added "
                                     "values run only the new runs.")
    swp.add_argument("--out", required=True, metavar="SWEEP", help="the sweep folder")
    where = swp.add_mutually_exclusive_group(required=True)
    where.add_argument("--tablet", metavar="DIR", help="an existing tablet folder for every run")
    where.add_argument("--prepare", action="append", default=[], metavar="NAME=VALUE",
                       help="a preparation parameter of the tablets (repeatable; seed, n, ... may also be in --grid)")
    swp.add_argument("--grid", action="append", default=[], metavar="NAME=V1,V2,...",
                     help="values of one parameter; every combination of the --grid's runs (repeatable)")
    swp.add_argument("--zip", action="append", default=[], metavar="NAME=V1,V2,...",
                     help="values taken position by position with the other --zip lists (repeatable)")
    swp.add_argument("--table", metavar="CSV", help="a CSV file, one run per row, parameters as columns")
    swp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                     help="a parameter fixed for every run (repeatable)")
    _add_preset(swp)
    swp.add_argument("--workers", type=int, default=None, metavar="N",
                     help="local processes, one thread each (default: the cores)")
    swp.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler (tcp://host:8786) instead of local "
                     "processes (default: none)")
    swp.add_argument("--checkpoint-s", type=float, default=300, metavar="S",
                     help="wall-clock seconds between each run's checkpoints (default: 300)")
    args = vars(parser.parse_args(argv))
    chosen = {"compress": (com, PRESETS), "prepare": (pre, TABLET_PRESETS)}.get(args["command"])
    if chosen and args["preset"] != "paper":
        given = {"dt"} if args.get("dt") else set()  # this first parse holds only the options given
        chosen[0].set_defaults(**below(chosen[1][args["preset"]], given))  # below the options given
        args = vars(parser.parse_args(argv))
    command = args.pop("command")
    if chosen:
        args.pop("preset")
    if command == "sweep":
        return _sweep(args)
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
                  f"{s['strain_at_peak']:.4f}, elastic slope {_number(s['elastic_slope'])}, xi_max = {s['xi_max']:.3f}, "
                  f"{s['healing_events']} healing events, {s['steps']} steps in {s['wall_clock_s']:.0f} s")
    except (ValueError, RuntimeError, TypeError, OSError) as e:
        print(f"healdem {command}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"healdem {command}: interrupted; rerun the same command to resume",
              file=sys.stderr)
        return 130
    return 0


def _pairs(items, option, lists):
    out = {}
    for item in items:
        name, eq, value = item.partition("=")
        if not eq or not name:
            raise ValueError(f"{option} {item!r} is invalid: must be NAME=VALUE{',VALUE...' if lists else ''}")
        out[name.strip().replace("-", "_")] = [v for v in value.split(",")] if lists else value
    return out


def _sweep(args) -> int:
    import pandas as pd

    from . import sweep

    try:
        rows = None
        if args["table"]:
            try:  # a user's table: pandas' parse errors say what, not which file
                rows = pd.read_csv(args["table"], dtype=str, keep_default_na=False).to_dict("records")
            except (OSError, ValueError, UnicodeDecodeError) as e:
                raise ValueError(f"--table {args['table']} is unreadable: {e}") from None
        grid, zipped, fixed = (_pairs(args["grid"], "--grid", True), _pairs(args["zip"], "--zip", True),
                               _pairs(args["set"], "--set", False))
        varied = set(grid) | set(zipped) | set(fixed) | {k for row in rows or [] for k in row}
        table = sweep.run(args["out"], tablet=args["tablet"],
                          prepare=_pairs(args["prepare"], "--prepare", False) if args["prepare"] else None,
                          grid=grid, zipped=zipped, rows=rows,
                          fixed={**below(PRESETS[args["preset"]], varied), **fixed}, workers=args["workers"],
                          scheduler=args["scheduler"], checkpoint_s=args["checkpoint_s"])
    except sweep.SweepFailed as e:
        print(f"healdem sweep: {e}", file=sys.stderr)
        return 1
    except (ValueError, RuntimeError, TypeError, OSError) as e:
        print(f"healdem sweep: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("healdem sweep: interrupted; rerun the same command to resume", file=sys.stderr)
        return 130
    print(f"healdem sweep: {len(table)} runs done, table in {args['out']}/sweep.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
