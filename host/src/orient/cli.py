# SPDX-License-Identifier: MIT
"""The ``orient`` command line: ``orient ports | listen | log | convert | smooth | plot | eval | send | probe | record``.

``main(argv)`` is a plain function (tests call it); data goes to stdout, diagnostics to stderr; the exit code is
returned. Where a command reads frames, ``--port`` takes a serial device, a pyserial URL (``loop://``,
``socket://host:port``), ``-`` for stdin, or a file holding a captured byte stream (``--input FILE`` says the
same). pyserial and smbus2 are imported only by the commands that need them.
"""
from __future__ import annotations

import argparse
import sys
from typing import List, Optional

DEFAULT_BAUD = 921600

EXIT_EPILOG = """exit codes (listen, log, plot --port, record; docs/HOST.md):
  0  done in full: the requested duration or count reached, the input read to its end, the device announced
     its end, or Ctrl-C/SIGTERM ended an open-ended run
  1  error: could not start (port, file, option value) or could not write (disk full)
  2  bad command line, or nothing can be shown here (no display, no interactive matplotlib backend)
  4  cut short: the port went away or a read failed before the requested duration/count (also Ctrl-C/SIGTERM
     before a requested --duration/--count); what was received is kept
  5  data lost: frames missing by sequence number, or late rows that could not be written in time order
  6  port busy: another process holds the port (its PID is named)
  7  the device restarted and --on-restart stop was given
  8  bytes arrived but no valid frame: not the Orient binary protocol (--format text? wrong --baud?)"""


def _positive(v: str) -> float:
    x = float(v)
    if not x > 0:
        raise argparse.ArgumentTypeError(f"{v} is not a positive number")
    return x


def _count(v: str) -> int:
    x = int(v)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"{v} is not a positive integer")
    return x


def _add_port(p: argparse.ArgumentParser, required: bool = True) -> None:
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--port", "-p", help="serial device, pyserial URL (loop://, socket://H:P), '-' or a capture file")
    g.add_argument("--input", "-i", dest="port", help="a captured byte stream file ('-' for stdin)")
    p.add_argument("--baud", "-b", type=int, default=DEFAULT_BAUD, help=f"baud rate (default {DEFAULT_BAUD})")


def _bus_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--bus", required=True,
                   help="I2C bus number (/dev/i2c-N), a device path, or fake[:PART[=TRACE.csv],...] for a "
                        "simulated bus (orient.fakebus)")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="orient", description="Orient host tool: read, log, plot and evaluate "
                                 "orientation from an Orient board; bring up an I2C IMU.")
    import orient

    ap.add_argument("--version", action="version", version=f"orient {orient.__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    sub.add_parser("ports", help="list serial ports", description="List serial ports with their descriptions.")

    p = sub.add_parser("listen", help="show orientation live", epilog=EXIT_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Show decoded orientation (quaternion, roll/pitch/yaw in degrees) with a status "
                                   "line: frame rate, dropped frames, CRC errors, garbage bytes. Piped, prints one "
                                   "CSV line per frame.")
    _add_port(p)
    p.add_argument("--duration", type=_positive, help="stop after S seconds")
    p.add_argument("--count", type=_count, help="stop after N orientation frames")

    p = sub.add_parser("log", help="record to CSV", epilog=EXIT_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Record orientation (and samples) to CSV, never half-written: FILE.part is "
                                   "renamed to FILE at the end (also on Ctrl-C or a pulled cable). See orient.log "
                                   "for the columns, device restarts and the exit codes (docs/HOST.md).")
    _add_port(p)
    p.add_argument("-o", "--output", required=True, help="CSV file to write (refused if it exists, unless --force)")
    p.add_argument("--duration", type=_positive, help="stop after S seconds")
    p.add_argument("--count", type=_count, help="stop after N rows")
    p.add_argument("--quiet", "-q", action="store_true", help="no status line")
    p.add_argument("--force", "-f", action="store_true", help="overwrite an existing FILE (and a stale FILE.part)")
    p.add_argument("--on-restart", choices=("continue", "stop"), default="continue",
                   help="a device restart: continue in the same file as a new segment (default), or stop (exit 7)")
    p.add_argument("--format", choices=("csv", "mcap"), help="file format (default: mcap for an .mcap name, else "
                   "csv); see docs/BRIDGES.md")
    p.add_argument("--mqtt", metavar="mqtt://HOST[:PORT]/TOPIC",
                   help="also publish every row (TOPIC/row) and STATUS (TOPIC/status) as JSON (docs/BRIDGES.md)")
    p.add_argument("--mqtt-buffer", type=_count, default=20000, metavar="N",
                   help="messages kept while the broker is away (default 20000; beyond: oldest dropped, counted)")
    p.add_argument("--mqtt-wait", type=float, default=5.0, metavar="S",
                   help="seconds to wait at the end for the broker to take the rest (default 5)")

    p = sub.add_parser("convert", help="a log as MCAP or a ROS 2 bag",
                       description="Convert an orient log (or orientd --replay output) to MCAP (Foxglove, "
                                   "PlotJuggler) or a ROS 2 bag (sensor_msgs/Imu, MagneticField). See "
                                   "docs/BRIDGES.md for topics, frames and covariances.")
    p.add_argument("log", help="orient log CSV or orientd --replay output")
    p.add_argument("-o", "--output", required=True, help="out.mcap, or a new folder for --format ros2")
    p.add_argument("--format", choices=("mcap", "ros2"), help="default: from the output's suffix (.mcap)")
    p.add_argument("--world-frame", default="world", help="world (ENU) frame id (default world)")
    p.add_argument("--frame-id", default="imu_link", help="body frame id (default imu_link)")

    p = sub.add_parser("smooth", help="offline estimate of a recording",
                       description="The offline (forward-backward) estimate of a trace or an orient log with raw "
                                   "samples: every row may use the samples after it (orient.smooth; the same code "
                                   "and output format as orientd --replay TRACE --offline).")
    p.add_argument("input", help="trace CSV, or an orient log recorded with SAMPLE frames")
    p.add_argument("-o", "--output", required=True, help="CSV to write ('-' = stdout)")
    p.add_argument("--mode", choices=("6d", "9d"), default="9d", help="default 9d")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="estimator setting, as orientd --replay --set (repeatable)")

    p = sub.add_parser("plot", help="plot live or from a file", epilog=EXIT_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Quaternion components, Euler angles and a 3-D view of the body axes. "
                                   "'orient plot FILE.csv -o out.png|svg' offline; 'orient plot --port P' live "
                                   "(with -o: collect for --duration, then write the image).")
    p.add_argument("file", nargs="?", help="an orient log, orientd --replay output or a trace with truth")
    _add_port(p, required=False)
    p.add_argument("-o", "--output", help="image to write (.png or .svg); without it a window opens")
    p.add_argument("--duration", type=_positive, help="live: stop after S seconds")
    p.add_argument("--window", type=_positive, default=10.0, help="live: seconds shown (default 10)")
    p.add_argument("--size", default="1200x800", help="image size in pixels, WxH (default 1200x800)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar (there is none when stderr is not a "
                   "terminal)")

    p = sub.add_parser("eval", help="error against truth",
                       description="Total, heading and inclination RMSE (BROAD definitions, orient.evaluate) of an "
                                   "estimate (orient log CSV or orientd --replay output) against a trace's truth, "
                                   "matched by nearest time (see orient.evalfiles).")
    p.add_argument("estimate")
    p.add_argument("trace")
    p.add_argument("-o", "--output", help="error-over-time plot (.png or .svg)")
    p.add_argument("--align", choices=("auto", "start", "none"), default="auto",
                   help="shift estimate time to the trace's start: auto (only when the ranges do not overlap), "
                        "start (always), none")
    p.add_argument("--offset", type=float, default=0.0, help="seconds added to the estimate's time first")
    p.add_argument("--tol", type=_positive, help="match tolerance in s (default: half the trace's sample step)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar (there is none when stderr is not a "
                   "terminal)")

    p = sub.add_parser("send", help="send a device command",
                       description="Send a command and print the reply. Commands: start, stop, rate HZ, "
                                   "content euler,bias,std|none [SAMPLES 0|1] [STATUS_MS], reset, zero-heading, "
                                   "calibrate SECONDS, mounting QW QX QY QZ, calibration gyro|acc|mag O1 O2 O3 "
                                   "M11..M33, mode gyro|6d|9d, version, config, status, query (version+config+"
                                   "status). Exit 0 OK, 1 the device refused, 2 bad command line, 3 no reply.")
    _add_port(p)
    p.add_argument("--timeout", type=_positive, help="seconds to wait for the reply (default 2; calibrate: +S)")
    p.add_argument("cmd", metavar="COMMAND")
    p.add_argument("values", nargs="*", metavar="VALUE")

    p = sub.add_parser("probe", help="scan an I2C bus for IMUs",
                       description="Scan an I2C bus (smbus2) and identify IMUs and magnetometers by their ID "
                                   "registers (see orient.probe for the table).")
    _bus_arg(p)
    p.add_argument("--bypass", action="store_true", help="turn on an MPU-9250's I2C bypass to see its AK8963")

    p = sub.add_parser("record", help="record raw samples from an I2C IMU into a trace", epilog=EXIT_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Read raw samples from an I2C IMU with smbus2 (no firmware) into a trace file "
                                   "(see orient.record for the register setup).")
    _bus_arg(p)
    p.add_argument("--imu", required=True, help="mpu6050 | mpu6500 | mpu9250 | lsm6dso | icm42688")
    p.add_argument("--addr", type=lambda v: int(v, 0), help="I2C address (default 0x68; LSM6DSO 0x6a)")
    p.add_argument("-o", "--output", required=True, help="trace CSV to write")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.add_argument("--rate", type=_positive, default=200.0, help="sample rate in Hz (default 200)")
    p.add_argument("--duration", type=_positive, help="stop after S seconds")
    p.add_argument("--count", type=_count, help="stop after N samples")
    p.add_argument("--gyro-range", type=int, default=2000, help="deg/s full scale (250, 500, 1000, 2000)")
    p.add_argument("--acc-range", type=int, default=16, help="g full scale (2, 4, 8, 16)")
    return ap


def _open_link(args):
    """(link, None) or (None, exit code) after saying why on stderr."""
    from orient.link import LinkError, open_link

    try:
        return open_link(args.port, args.baud), None
    except LinkError as e:
        print(f"orient {args.command}: {e}", file=sys.stderr)
        return None, e.code


def open_bus(spec: str):
    """An smbus2.SMBus for a number or /dev/i2c-N path, or a fake bus for ``fake...``."""
    if spec.startswith("fake"):
        from orient.fakebus import fake_bus_from_spec

        return fake_bus_from_spec(spec)
    try:
        from smbus2 import SMBus
    except ImportError:
        raise OSError("smbus2 is not installed (pip install smbus2)") from None
    return SMBus(int(spec) if spec.isdigit() else spec)


def _check_bridges(args) -> Optional[str]:
    """orient log --format mcap / --mqtt: what cannot work, said before the port is opened."""
    if args.format == "mcap" or (args.format is None and args.output.lower().endswith(".mcap")):
        from orient.convert import ConvertError
        from orient.mcapio import _mcap

        try:
            _mcap()
        except ConvertError as e:
            return str(e)
    if args.mqtt:
        from orient.mqtt import MqttError, parse_url

        try:
            parse_url(args.mqtt)
        except MqttError as e:
            return str(e)
        if not args.mqtt_wait >= 0:
            return f"--mqtt-wait {args.mqtt_wait}: expected seconds >= 0"
    return None


def _size(v: str) -> tuple:
    try:
        w, h = (int(x) for x in v.lower().split("x"))
        if w < 100 or h < 100:
            raise ValueError
        return w, h
    except ValueError:
        raise SystemExit(f"orient plot: --size {v!r}: expected WxH in pixels, e.g. 1200x800") from None


def main(argv: Optional[List[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _run(args)
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] != "matplotlib":
            raise
        from orient import missing_plot_extra

        print(missing_plot_extra(f"orient {args.command}"), file=sys.stderr)
        return 2
    except BrokenPipeError:
        # stdout closed early (orient listen | head): not an error; keep Python from complaining at exit.
        try:
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except OSError:
            pass
        return 0


def _run(args) -> int:
    cmd = args.command
    if cmd == "ports":
        from orient.link import LinkError, list_ports

        try:
            ports = list_ports()
        except LinkError as e:
            print(f"orient ports: {e}", file=sys.stderr)
            return 1
        if not ports:
            print("orient ports: no serial ports found", file=sys.stderr)
        for dev, desc, hwid in ports:
            print(f"{dev}\t{desc}\t{hwid}")
        return 0
    if cmd == "eval":
        from orient.evalfiles import run_eval

        return run_eval(args.estimate, args.trace, args.output, args.align, args.tol, args.offset, quiet=args.quiet)
    if cmd == "smooth":
        from orient.smooth import smooth

        return smooth(args.input, args.output, args.mode, args.set)
    if cmd == "convert":
        from orient.convert import run_convert

        return run_convert(args.log, args.output, args.format, args.world_frame, args.frame_id)
    if cmd == "plot":
        size = _size(args.size)
        if args.file and args.port:
            print("orient plot: give a FILE or --port, not both", file=sys.stderr)
            return 2
        if args.file:
            from orient.plot import run_plot_file

            return run_plot_file(args.file, args.output, size, quiet=args.quiet)
        if not args.port:
            print("orient plot: give a FILE.csv to plot, or --port for a live plot", file=sys.stderr)
            return 2
        from orient.plot import LivePlot, OutputProblem, check_image_output

        if args.output is not None:
            try:
                check_image_output(args.output)
            except OutputProblem as e:
                print(f"orient plot: {e}", file=sys.stderr)
                return 1
        link, code = _open_link(args)
        if link is None:
            return code

        return LivePlot(link, window=args.window).run(args.output, args.duration, size)
    if cmd in ("probe", "record"):
        name = args.bus if not args.bus.isdigit() else f"/dev/i2c-{args.bus}"
        if cmd == "record":
            from orient.log import OutputError, check_output

            try:  # before the bus is touched: a directory, or an existing file without --force
                check_output(args.output, args.force)
            except OutputError as e:
                print(f"orient record: {e}", file=sys.stderr)
                return 1
        try:
            bus = open_bus(args.bus)
        except (OSError, ValueError) as e:
            from orient.link import os_error_text

            why = os_error_text(name, e) if isinstance(e, OSError) and e.errno else \
                f"{name}: {getattr(e, 'strerror', None) or e}"
            print(f"orient {cmd}: cannot open I2C bus {why}", file=sys.stderr)
            return 1
        try:
            if cmd == "probe":
                from orient.probe import run_probe

                return run_probe(bus, name, args.bypass)
            from orient.record import run_record

            clock = getattr(bus, "clock", None)
            sleep = getattr(bus, "sleep", None)
            kw = {"clock": clock, "sleep": sleep} if clock and sleep else {}
            return run_record(bus, args.imu, args.output, args.rate, args.count, args.duration, args.gyro_range,
                              args.acc_range, args.addr, name, **kw)
        finally:
            bus.close()
    if cmd == "log":
        from orient.log import OutputError, check_output

        try:
            check_output(args.output, args.force)  # before the port is opened
        except OutputError as e:
            print(f"orient log: {e}", file=sys.stderr)
            return 1
        bad = _check_bridges(args)
        if bad:
            print(f"orient log: {bad}", file=sys.stderr)
            return 1
    link, code = _open_link(args)
    if link is None:
        return code
    if cmd == "listen":
        from orient.listen import run_listen

        return run_listen(link, args.duration, args.count)
    if cmd == "log":
        from orient.log import run_log

        sinks, writer_class = [], None
        if args.format == "mcap" or (args.format is None and args.output.lower().endswith(".mcap")):
            from orient.mcapio import McapLogWriter as writer_class
        if args.mqtt:
            from orient.mqtt import Publisher

            sinks.append(Publisher(args.mqtt, args.mqtt_buffer, args.mqtt_wait))
        rc = run_log(link, args.output, args.duration, args.count, quiet=args.quiet, force=args.force,
                     on_restart=args.on_restart, sinks=sinks, writer_class=writer_class)
        for sk in sinks:  # a message the broker never got is data lost (exit 5), unless worse already happened
            if sk.close() and rc == 0:
                from orient.link import EXIT_DATA_LOST

                rc = EXIT_DATA_LOST
        return rc
    if cmd == "send":
        from orient.send import run_send

        return run_send(link, args.cmd, args.values, args.timeout)
    raise AssertionError(cmd)


if __name__ == "__main__":
    sys.exit(main())
