# SPDX-License-Identifier: MIT
"""The ``imusim`` command line: generate, import, allan, fit, plot. ``main(argv)`` returns the exit status."""
from __future__ import annotations

import argparse
import sys
from typing import List, Optional

from orient.progress import bar, file_bar
from orient.trace import TraceError, read_trace, write_trace


class CliError(Exception):
    """A user error: printed as one line ``imusim: message``, exit status 2."""


def _cmd_import(args: argparse.Namespace) -> int:
    from imusim.importers import import_file

    opts = {"platform": args.platform, "standardised": args.standardised} if args.kind == "sensorlogger" else {}
    trace = import_file(args.kind, args.file, **opts)
    trace = _segment(trace, args, args.file)
    _write(args.output, trace, exact=args.exact, quiet=args.quiet)
    print(f"imusim: wrote {len(trace)} samples to {_where(args.output)}", file=sys.stderr)
    return 0


def _floats(text: str, n: int, what: str) -> List[float]:
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        raise CliError(f"{what}: {text!r} is not {n} comma-separated numbers") from None
    if len(v) != n:
        raise CliError(f"{what}: {text!r} is not {n} comma-separated numbers")
    return v


def _params(items: List[str]) -> dict:
    out = {}
    for it in items or []:
        if "=" not in it:
            raise CliError(f"--param {it!r}: expected KEY=VALUE")
        k, v = it.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            raise CliError(f"--param {it!r}: {v!r} is not a number") from None
    return out


def _cmd_generate(args: argparse.Namespace) -> int:
    from imusim.generate import generate

    try:
        with bar(desc="generating", quiet=args.quiet) as b:
            trace = generate(args.scenario, args.preset, args.rate, args.duration, args.seed, gyro_model=args.gyro_model,
                         noise_free=args.noise_free, jitter_s=args.jitter, drop_prob=args.drop,
                         mag_rate_hz=args.mag_rate, earth_field=_floats(args.earth_field, 3, "--earth-field"),
                         params=_params(args.param),
                         gyro_bias=None if args.gyro_bias is None else _floats(args.gyro_bias, 3, "--gyro-bias"),
                         progress=b.update_to)
    except ValueError as e:
        raise CliError(str(e)) from None
    _write(args.output, trace, exact=args.exact or args.noise_free, quiet=args.quiet)
    print(f"imusim: wrote {len(trace)} samples ({trace.meta['scenario']}) to {_where(args.output)}", file=sys.stderr)
    return 0


def _write(path: str, trace, exact: bool, quiet: bool = False) -> None:
    """Write a trace to a path, or to stdout for '-' (to pipe into orientd --replay -)."""
    with bar(len(trace), f"writing {_where(path)}", unit="rows", unit_scale=True, quiet=quiet) as b:
        write_trace(sys.stdout if path == "-" else path, trace, exact=exact, progress=b.update_to)
    if path == "-":
        sys.stdout.flush()


def _where(path: str) -> str:
    return "stdout" if path == "-" else path


def _read(path: str, quiet: bool = False):
    with file_bar(path if path != "-" else sys.stdin, "reading", quiet=quiet) as b:
        return read_trace(sys.stdin if path == "-" else path, progress=b.update_to)


def _segment(trace, args: argparse.Namespace, name: str):
    """The samples with start <= t <= end (--start/--end, in the trace's own t), e.g. the rest period of a longer
    recording or the moving part of a dataset trial."""
    from orient.trace import Trace

    lo = -float("inf") if args.start is None else args.start
    hi = float("inf") if args.end is None else args.end
    keep = (trace.t >= lo) & (trace.t <= hi)
    if keep.all():
        return trace
    if keep.sum() < 30:
        raise CliError(f"{name}: only {int(keep.sum())} samples between t = {lo:g} and {hi:g} s")
    pick = (lambda a: None if a is None else a[keep])  # noqa: E731
    return Trace(t=trace.t[keep], gyr=trace.gyr[keep], acc=trace.acc[keep], mag=pick(trace.mag),
                 quat=pick(trace.quat), moving=pick(trace.moving), meta=trace.meta)


def _cmd_allan(args: argparse.Namespace) -> int:
    from imusim.allan import analyse_trace, format_table, plot_allan

    trace = _segment(_read(args.trace, args.quiet), args, args.trace)
    try:
        with bar(desc="Allan deviation", unit="tau", quiet=args.quiet) as b:
            res = analyse_trace(trace, progress=b.update_to)
    except ValueError as e:
        raise CliError(f"{args.trace}: {e}") from None
    print(f"# {args.trace}: {len(trace)} samples at {res['rate_hz']:.6g} Hz, {trace.t[-1] - trace.t[0]:.1f} s")
    print("# noise density: the -1/2 slope line at tau = 1 s; bias instability: min(adev) / 0.664")
    print(format_table(res))
    if not all(f.floor_reached for key in ("gyro_fit", "accel_fit") for f in res[key]):
        print("# <=: the minimum is at the longest usable tau (record/20): the true floor may be lower (a longer "
              "record would tell): bias instability is an upper bound")
    for w in res["warnings"]:
        print(f"imusim: warning: {w}", file=sys.stderr)
    if args.output:
        plot_allan(res, args.output, title=f"{args.trace} - {trace.source}")
        print(f"imusim: wrote {args.output}", file=sys.stderr)
    return 0


def _cmd_fit(args: argparse.Namespace) -> int:
    import json

    from imusim.fit import fit_preset

    trace = _segment(_read(args.trace), args, args.trace)
    try:
        preset = fit_preset(trace, base=args.base, name=args.name or None)
    except ValueError as e:
        raise CliError(f"{args.trace}: {e}") from None
    import re

    text = json.dumps(preset, indent=2)
    # One line per vector or matrix row, for a person reading the preset.
    text = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
    with open(args.output, "w", encoding="utf-8") as f:
        f.write(text + "\n")
    print(f"imusim: wrote preset {preset['name']!r} to {args.output}", file=sys.stderr)
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from imusim.plot import plot_trace

    trace = _read(args.trace)
    plot_trace(trace, args.output, title=args.title or f"{args.trace}: {trace.source}")
    print(f"imusim: wrote {args.output}", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    from imusim.motion import scenario_help
    from imusim.sensor import preset_help

    lists = f"scenarios:\n{scenario_help()}\n\npresets (or a JSON file from 'imusim fit'):\n{preset_help()}"
    p = argparse.ArgumentParser(prog="imusim", description="Orient's IMU trace generator with exact ground truth, "
                                "dataset importers and Allan-deviation tools. 'imusim COMMAND --help' for each.",
                                epilog=lists,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    import imusim

    p.add_argument("--version", action="version", version=f"imusim {imusim.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    pg = sub.add_parser("generate", help="generate a trace with exact truth", epilog=lists,
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Generate a trace: SCENARIO's motion with exact truth seen through PRESET's "
                                    "sensor model. Gyro samples are interval-average rates by default "
                                    "(--gyro-model), so exp-map integration of noise-free output reproduces truth.")
    pg.add_argument("scenario", metavar="SCENARIO", help="motion scenario (listed below)")
    pg.add_argument("--preset", default="mpu9250", help="sensor preset name or JSON file (default mpu9250)")
    pg.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="sample rate (default 100)")
    pg.add_argument("--duration", type=float, default=10.0, metavar="S", help="seconds (default 10)")
    pg.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (default 0)")
    pg.add_argument("--gyro-model", choices=["average", "instant"], default="average",
                    help="average: interval-average rate log(q[k-1]^-1 q[k])/dt (default); instant: rate at t[k]")
    pg.add_argument("--noise-free", action="store_true", help="ideal sensor (no noise, errors, quantization)")
    pg.add_argument("--jitter", type=float, default=None, metavar="S", help="sample-time jitter std (s)")
    pg.add_argument("--drop", type=float, default=None, metavar="P", help="probability of dropping each sample")
    pg.add_argument("--mag-rate", type=float, default=None, metavar="HZ", help="magnetometer rate (default preset's)")
    pg.add_argument("--earth-field", default="0,20,-45", metavar="E,N,U", help="world field in uT (default 0,20,-45)")
    pg.add_argument("--gyro-bias", default=None, metavar="X,Y,Z",
                    help="constant gyro bias in rad/s (default: drawn within the preset's tolerance)")
    pg.add_argument("--param", action="append", metavar="KEY=VALUE", help="scenario parameter (repeatable)")
    pg.add_argument("--exact", action="store_true", help="round-trip exact numbers (default with --noise-free)")
    pg.add_argument("-o", "--output", required=True, help="trace CSV to write ('-' = stdout)")
    pg.add_argument("--quiet", "-q", action="store_true", help="no progress bar (there is none when stderr is not a "
                    "terminal)")
    pg.set_defaults(func=_cmd_generate)

    pi = sub.add_parser("import", help="convert a public dataset file into a trace CSV",
                        description="Convert a dataset file into a trace: broad (.hdf5, with truth), fusion "
                                    "(x-io Fusion CSV, deg/s and g converted to SI), vqf (VQF .npz), "
                                    "sensorlogger (a Sensor Logger phone recording: folder or zip export).")
    pi.add_argument("kind", choices=["broad", "fusion", "vqf", "sensorlogger"], help="dataset format")
    pi.add_argument("file", help="dataset file (sensorlogger: the recording's folder or zip)")
    pi.add_argument("--platform", choices=["ios", "android"],
                    help="sensorlogger: the phone's platform where metadata.csv does not say it")
    pi.add_argument("--standardised", action="store_true",
                    help="sensorlogger, iOS: recorded with 'Standardise Units & Frames' on (Android signs)")
    pi.add_argument("-o", "--output", required=True, help="trace CSV to write ('-' = stdout)")
    pi.add_argument("--exact", action="store_true", help="write every value round-trip exact (default 9 digits)")
    pi.add_argument("--start", type=float, metavar="S", help="keep samples with t >= S (s)")
    pi.add_argument("--end", type=float, metavar="S", help="keep samples with t <= S (s)")
    pi.add_argument("--quiet", "-q", action="store_true", help="no progress bar (there is none when stderr is not a "
                    "terminal)")
    pi.set_defaults(func=_cmd_import)

    pa = sub.add_parser("allan", help="Allan deviation, noise density and bias instability of a trace at rest",
                        description="Overlapping Allan deviation per gyro and accelerometer axis of a trace recorded "
                                    "at rest; prints noise density (the -1/2 slope line at tau = 1 s), bias "
                                    "instability (minimum / 0.664) and bias random walk, with units.")
    pa.add_argument("trace", metavar="TRACE", help="trace CSV ('-' = stdin)")
    pa.add_argument("-o", "--output", help="write the Allan plot here (PNG/SVG/PDF)")
    pa.add_argument("--start", type=float, default=None, metavar="S", help="use samples from t = S")
    pa.add_argument("--end", type=float, default=None, metavar="S", help="use samples up to t = S")
    pa.add_argument("--quiet", "-q", action="store_true", help="no progress bar (there is none when stderr is not a "
                    "terminal)")
    pa.set_defaults(func=_cmd_allan)

    pf = sub.add_parser("fit", help="write a sensor preset (JSON) matching a trace at rest",
                        description="Fit noise density and bias random walk per axis from a trace at rest (Allan "
                                    "deviation) and write a preset that 'imusim generate --preset FILE' accepts.")
    pf.add_argument("trace", metavar="TRACE", help="trace CSV at rest ('-' = stdin)")
    pf.add_argument("-o", "--output", required=True, help="preset JSON to write")
    pf.add_argument("--base", default=None, help="preset whose ranges, quantization and tolerances to keep "
                                                 "(default: none: an otherwise ideal sensor)")
    pf.add_argument("--name", default="", help="preset name (default: fit:<trace source>)")
    pf.add_argument("--start", type=float, default=None, metavar="S", help="use samples from t = S")
    pf.add_argument("--end", type=float, default=None, metavar="S", help="use samples up to t = S")
    pf.set_defaults(func=_cmd_fit)

    pp = sub.add_parser("plot", help="plot a trace's signals and truth to an image",
                        description="Plot gyro, accelerometer, magnetometer and truth (roll/pitch/yaw) of a trace.")
    pp.add_argument("trace", metavar="TRACE", help="trace CSV ('-' = stdin)")
    pp.add_argument("-o", "--output", required=True, help="image to write (PNG/SVG/PDF)")
    pp.add_argument("--title", default="", help="figure title")
    pp.set_defaults(func=_cmd_plot)
    return p


def main(argv: Optional[List[str]] = None) -> int:
    from imusim.importers import DatasetError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] != "matplotlib":
            raise
        print(f"imusim {args.command}: plotting needs matplotlib, which is not installed; it is the optional "
              "'plot' extra: pip install 'orient-imusim[plot]' (or pip install matplotlib)", file=sys.stderr)
        return 2
    except (CliError, TraceError, DatasetError) as e:
        print(f"imusim: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"imusim: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
