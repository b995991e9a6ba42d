# SPDX-License-Identifier: MIT
"""`orientd --replay` on malformed traces: non-zero exit, ONE clear stderr line naming the file and line, no crash.

Drives the built binary ($ORIENT_BUILD_DIR/orientd, default <repo>/build/orientd) the way a user would, so this covers
the trace reader (firmware/app/trace.c) and the replay tool's handling of its errors together.
"""
import math
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build"))
ORIENTD = BUILD / "orientd"

pytestmark = pytest.mark.skipif(
    not (ORIENTD.is_file() and os.access(ORIENTD, os.X_OK)),
    reason=f"orientd is not built at {ORIENTD} (build the tree, or set ORIENT_BUILD_DIR)",
)

HDR = "t,gx,gy,gz,ax,ay,az\n"
ROW0 = "0,0,0,0,0,0,9.81\n"
ROW1 = "0.01,0,0,0,0,0,9.81\n"

# name -> (trace text, line the message must name, words the message must contain)
MALFORMED = {
    "empty_file": ("", 1, "no header"),
    "metadata_only": ("# source: test\n# rate_hz: 100\n", 3, "no header"),
    "bad_header": ("time,gyro_x,gyro_y\n" + ROW0, 1, "'t'"),
    "missing_column": ("t,gx,gy,gz,ax,ay\n0,0,0,0,0,0\n", 1, "'az'"),
    "duplicate_column": ("t,gx,gy,gz,ax,ay,az,gx\n", 1, "'gx'"),
    "text_in_number": (HDR + ROW0 + "0.01,0,abc,0,0,0,9.81\n", 3, "'abc'"),
    "wrong_column_count": (HDR + ROW0 + "0.01,0,0,0,0,9.81\n", 3, "fields"),
    "non_increasing_time": (HDR + ROW0 + ROW1 + "0.01,0,0,0,0,0,9.81\n", 4, "t"),
    "decreasing_time": (HDR + "1,0,0,0,0,0,9.81\n0.5,0,0,0,0,0,9.81\n", 3, "t"),
    "nan_time": (HDR + ROW0 + "nan,0,0,0,0,0,9.81\n", 3, "'t'"),
    "inf_value": (HDR + ROW0 + "0.01,inf,0,0,0,0,9.81\n", 3, "infinite"),
    "minus_inf_value": (HDR + "0,0,0,0,0,0,-Inf\n", 2, "infinite"),
    "overflow_value": (HDR + "0,0,0,1e999,0,0,9.81\n", 2, "out of range"),
    "partial_group": (HDR + "0,0.1,,0.3,0,0,9.81\n", 2, "'gy'"),
    "blank_line_inside": (HDR + ROW0 + "\n" + ROW1, 3, "blank"),
    "over_long_line": (HDR + ROW0 + "0.01," + "0" * 5000 + ",0,0,0,0,9.81\n", 3, "longer"),
    "binary_garbage": ("t,gx,gy,gz,ax,ay,az\n\x00\x01\x02\n", 2, "NUL"),
}


def run(args, stdin_text=None):
    return subprocess.run(
        [str(ORIENTD), *args],
        input=None if stdin_text is None else stdin_text.encode("utf-8", "surrogateescape"),
        stdin=None if stdin_text is not None else subprocess.DEVNULL,
        capture_output=True,
        timeout=20,
    )


def check_one_error_line(proc, where, words):
    err = proc.stderr.decode("utf-8", "replace")
    assert proc.returncode > 0, f"exit {proc.returncode} (want a non-zero exit, not a signal); stderr: {err!r}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"want ONE stderr line, got {len(lines)}: {err!r}"
    line = lines[0]
    assert where in line, f"message {line!r} does not name {where!r}"
    assert words in line, f"message {line!r} does not say {words!r}"
    for bad in ("Traceback", "AddressSanitizer", "runtime error", "Segmentation", "core dumped"):
        assert bad not in err
    return line


@pytest.mark.parametrize("name", sorted(MALFORMED))
@pytest.mark.parametrize("mode", ["gyro", "6d"])
def test_malformed_trace_file(tmp_path, name, mode):
    text, line, words = MALFORMED[name]
    path = tmp_path / f"{name}.csv"
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    proc = run(["--replay", str(path), "--mode", mode])
    check_one_error_line(proc, f"{path}:{line}:", words)


@pytest.mark.parametrize("name", ["text_in_number", "non_increasing_time", "empty_file", "inf_value"])
def test_malformed_trace_on_stdin(name):
    text, line, words = MALFORMED[name]
    proc = run(["--replay", "-", "--mode", "6d"], stdin_text=text)
    check_one_error_line(proc, f":{line}:", words)


def test_nonexistent_path(tmp_path):
    path = tmp_path / "no_such_dir" / "trace.csv"
    proc = run(["--replay", str(path)])
    line = check_one_error_line(proc, str(path), "cannot open")
    assert "No such file" in line


def test_directory_path(tmp_path):
    proc = run(["--replay", str(tmp_path)])
    check_one_error_line(proc, f"{tmp_path}:1:", "read error")


def test_well_formed_trace_still_replays(tmp_path):
    """The same harness on a good trace (optional columns empty at some rows): exit 0, one row per sample."""
    text = (
        "# rate_hz: 100\n"
        "t,gx,gy,gz,ax,ay,az,mx,my,mz,extra\n"
        "0,0,0,0,0,0,9.81,20,0,-40,a\n"
        "0.01,0.01,0,0,0,0,9.81,,,,b\n"
        "0.02,0.01,0,0,0,0,9.81,nan,nan,nan,c\n"
    )
    for mode in ("gyro", "6d", "9d"):
        proc = subprocess.run(
            [str(ORIENTD), "--replay", "-", "--mode", mode], input=text.encode(), capture_output=True, timeout=20
        )
        assert proc.returncode == 0, proc.stderr.decode()
        out = proc.stdout.decode().strip().splitlines()
        assert out[0].startswith("t,qw,qx,qy,qz")
        assert len(out) == 4


@pytest.mark.parametrize(
    "assignment, words",
    [
        ("no_such_setting=1", "unknown estimator setting 'no_such_setting'"),
        ("tau_acc", "NAME=VALUE"),
        ("=3", "NAME=VALUE"),
        ("tau_acc=fast", "'fast' is not a number"),
        ("tau_acc=nan", "is not a number"),
        ("tau_acc=-1", "outside"),
        ("mag_delay_comp=0.5", "not a whole number"),
    ],
)
def test_bad_set_argument(assignment, words):
    """--set NAME=VALUE names an estimator setting; a bad one is a usage error (exit 2) that says what is wrong."""
    proc = run(["--replay", "-", "--set", assignment], stdin_text=HDR + ROW0)
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert words in err.splitlines()[0], err
    assert proc.stdout == b""


def test_set_changes_the_estimator(tmp_path):
    """--set reaches the estimator: after the accelerometer tilts by 30 deg (the gyro still), the estimate follows at
    the rate the accelerometer time constants say."""
    level, tilted = "0,9.81", f"{9.81 * 0.5:.4f},{9.81 * 0.8660254:.4f}"
    rows = [HDR] + [f"{i * 0.01:.2f},0,0,0,0,{level if i < 300 else tilted}\n" for i in range(1000)]
    path = tmp_path / "tilt.csv"
    path.write_text("".join(rows))

    def last_w(*extra):
        proc = run(["--replay", str(path), "--mode", "6d", *extra])
        assert proc.returncode == 0, proc.stderr.decode()
        return [float(x) for x in proc.stdout.decode().strip().splitlines()[-1].split(",")[1:5]]

    def tilt_deg(q):
        return math.degrees(2 * math.asin(min(1.0, math.hypot(q[1], q[2]))))

    # tau_acc 10 s: the 1/n start (until tau_acc worth of samples) lasts the whole 10 s trace, so the two stages
    # are running averages and sample j's weight is ln(N / j): the tilted 70 % weigh 1 - a + a ln a = 0.339
    # (a = 0.3), which turns the average by atan2(0.339 sin 30, 0.661 + 0.339 cos 30) = 10.07 deg
    default, same = last_w(), last_w("--set", "tau_acc=2.5")
    slow = last_w("--set", "tau_acc=10")
    assert same == default
    assert abs(tilt_deg(slow) - 10.07) < 0.05, tilt_deg(slow)
    # the default (2.5 s, warm after 2.5 s, then at rest the longer 10 s) follows further
    assert tilt_deg(default) > tilt_deg(slow) + 3, (tilt_deg(default), tilt_deg(slow))
    assert run(["--replay", str(path), "--set", "mag_delay_comp=true"]).returncode == 0
