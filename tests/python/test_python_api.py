# SPDX-License-Identifier: MIT
"""The Python API (CONVENTIONS.md, "Python contract"): orient.read_trace / read_log / Estimator / estimate.

The estimator runs the C core in-process (orient.estimator over $ORIENT_BUILD_DIR/liborient_capi.so, the
build's target orient_capi); its results must equal what the same build's ``orientd --replay`` prints, to the
last printed digit, on a trace with magnetometer gaps, rows without gyro or accelerometer, a time gap and
Unix-epoch timestamps. Also: `orientd --replay` keeps t to 1e-6 s up to t = 1e10 (issue 12, item 3).
Skips, saying why, when the build (orientd or the library) is not there.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build"))
ORIENTD = BUILD / "orientd"
LIB = BUILD / "liborient_capi.so"

needs_orientd = pytest.mark.skipif(not ORIENTD.exists(),
                                   reason=f"orientd is not built at {ORIENTD} (build the tree, or set ORIENT_BUILD_DIR)")
needs_lib = pytest.mark.skipif(not LIB.exists(), reason=f"the core library is not built at {LIB} (target "
                               "orient_capi; build the tree, or set ORIENT_BUILD_DIR)")


@pytest.fixture(autouse=True)
def _use_this_build(monkeypatch):
    """Every test loads the library of the build whose orientd it compares against."""
    monkeypatch.setenv("ORIENT_BUILD_DIR", str(BUILD))
    monkeypatch.delenv("ORIENT_LIB", raising=False)


def replay_text(trace: Path, mode: str, *extra: str) -> list:
    p = subprocess.run([str(ORIENTD), "--replay", str(trace), "--mode", mode, *extra], capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags"
    return [ln.split(",") for ln in lines[1:]]


def awkward_trace(tmp_path: Path, t0: float = 0.0, truth: bool = True) -> Path:
    """A simulated 9D trace with the cases the per-sample rule must handle alike in C and Python."""
    from imusim.cli import main as imusim_main
    from orient.trace import read_trace, write_trace

    raw = tmp_path / "raw.csv"
    assert imusim_main(["generate", "handheld", "--preset", "mpu9250", "--rate", "200", "--duration", "12",
                        "--seed", "5", "--mag-rate", "50", "--jitter", "0.0002", "-o", str(raw)]) == 0
    tr = read_trace(raw)
    n = len(tr)
    tr.gyr[[40, 41, 700]] = np.nan        # no gyro at these samples: not integrated, flagged
    tr.acc[[90, 1500, 1501, 1502]] = np.nan  # no accelerometer here
    tr.mag[600:900] = np.nan              # a 1.5 s magnetometer outage (besides its lower rate)
    tr.t = tr.t.copy()
    tr.t[1800:] += 0.5                    # a time gap (longer than 0.1 s and 5 steps)
    tr.t += t0
    if not truth:
        tr.quat = None
    assert n > 2000 and np.isnan(tr.mag).all(axis=1).sum() > n // 2
    out = tmp_path / "awkward.csv"
    write_trace(out, tr, exact=True)
    return out


def decimals(field: str) -> int:
    return len(field.split(".")[1]) if "." in field else 0


def assert_equal_to_printed(rows: list, q: np.ndarray, bias: np.ndarray, incl: np.ndarray, head: np.ndarray,
                            flags: np.ndarray) -> None:
    """Every value, rounded as orientd prints it, is the printed value (to its last digit)."""
    assert len(rows) == len(q)
    cols = [q[:, 0], q[:, 1], q[:, 2], q[:, 3], bias[:, 0], bias[:, 1], bias[:, 2], incl, head]
    for j, col in enumerate(cols, start=1):
        printed = np.array([float(r[j]) for r in rows])
        dec = decimals(rows[0][j])
        assert dec in (7, 9)
        # the printed value is the estimate rounded to `dec` decimals: within half a unit of the last digit
        # (plus a rounding margin of the decimal conversion itself); a different estimate is off by far more
        err = np.abs(printed - col)
        k = int(np.argmax(err))
        assert err[k] <= 0.5 * 10.0 ** -dec * (1 + 1e-6) + 1e-15, (j, k, rows[k][j], col[k])
        # and to the digit: the Python value formatted the same way reads back as the same text in all but
        # exact half-way cases
        same = sum(f"{v:.{dec}f}" == r[j] or f"{v:.{dec}f}" == "-" + r[j] or "-" + f"{v:.{dec}f}" == r[j]
                   for v, r in zip(col[:500], rows[:500]))
        assert same >= 499, (j, same)
    assert np.array_equal(flags, np.array([int(r[10]) for r in rows], dtype=np.uint32))


# --- replay t digits (issue 12, item 3) ------------------------------------------------------------------------

@needs_orientd
@pytest.mark.parametrize("t0", [1.7e9, 9.9e9, 0.0, -5.0])
def test_replay_keeps_t_to_a_microsecond(tmp_path, t0):
    from orient.trace import read_trace

    path = tmp_path / "epoch.csv"
    n = 3000
    t = t0 + np.arange(n) * 0.0025 + np.linspace(0, 1e-6, n) * (np.arange(n) % 7)  # sub-ms, irregular steps
    lines = ["t,gx,gy,gz,ax,ay,az"] + [f"{float(x)!r},0.01,-0.02,0.005,0.1,0.2,9.8" for x in t]
    path.write_text("\n".join(lines) + "\n")
    rows = replay_text(path, "6d")
    out = np.array([float(r[0]) for r in rows])
    tin = read_trace(path).t
    assert len(np.unique(out)) == n  # 46 distinct t out of 12,857 rows before: every row keeps its own t
    assert np.max(np.abs(out - tin)) <= 1e-6
    assert rows[0][0] == f"{t[0]:.16g}"


@needs_orientd
def test_replay_t_at_1e10(tmp_path):
    path = tmp_path / "big.csv"
    # doubles are 1.9e-6 apart here: steps of a few of them
    t = [9999999999.000004, 9999999999.000008, 9999999999.999996, 10000000000.0, 10000000000.000004]
    assert len(set(t)) == len(t)
    path.write_text("t,gx,gy,gz,ax,ay,az\n" + "".join(f"{x!r},0,0,0,0,0,9.8\n" for x in t))
    out = np.array([float(r[0]) for r in replay_text(path, "6d")])
    assert np.max(np.abs(out - np.array(t))) <= 1e-6
    assert len(np.unique(out)) == len(t)


# --- the estimator equals orientd --replay ---------------------------------------------------------------------

@needs_orientd
@needs_lib
@pytest.mark.parametrize("mode", ["9d", "6d"])
def test_estimate_equals_replay(tmp_path, mode):
    import orient
    from orient.estimator import library_path

    path = awkward_trace(tmp_path, t0=1.7e9)
    tr = orient.read_trace(path)
    est = orient.Estimator(mode=mode)
    assert library_path() == LIB
    q = est.update_batch(tr.t, tr.gyr, tr.acc, tr.mag)
    rows = replay_text(path, mode)
    assert_equal_to_printed(rows, q, est.bias, est.incl_std, est.heading_std, est.flags)
    # orient.read_log reads that output back: the same t as the trace (Unix epoch here), the same quaternions
    out = tmp_path / "replay.csv"
    out.write_text("t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags\n" + "".join(",".join(r) + "\n" for r in rows))
    log = orient.read_log(out)
    assert np.max(np.abs(log.t - tr.t)) <= 1e-6 and np.max(np.abs(log.quat - q)) <= 5e-10 * (1 + 1e-6)
    bad = orient.estimator.FLAGS["BAD_INPUT"]
    assert all(est.flags[i] & bad for i in (40, 41, 700))
    assert est.flags[1800] & orient.estimator.FLAGS["GAP"]
    # the one-call form is the same computation, also after every submodule of the package has been imported
    # (none of them shadows the function)
    import orient.cli  # noqa: F401
    import orient.evalfiles  # noqa: F401

    assert np.array_equal(orient.estimate(tr.t, tr.gyr, tr.acc, tr.mag, mode=mode), q)


@needs_orientd
@needs_lib
def test_batches_in_pieces_equal_one_run_and_replay_with_settings(tmp_path):
    import orient

    path = awkward_trace(tmp_path)
    tr = orient.read_trace(path)
    settings = dict(tau_acc=2.0, tau_scale=0.0, gyr_noise=0.0003, mag_delay_comp=False)
    whole = orient.estimate(tr.t, tr.gyr, tr.acc, tr.mag, mode="9d", **settings)
    est = orient.Estimator("9d", **settings)
    cuts = [0, 1, 333, 1799, 1800, 2400, len(tr)]
    parts = [est.update_batch(tr.t[a:b], tr.gyr[a:b], tr.acc[a:b], tr.mag[a:b]) for a, b in zip(cuts, cuts[1:])]
    assert np.array_equal(np.concatenate(parts), whole)
    extra = [x for k, v in settings.items() for x in ("--set", f"{k}={int(v) if isinstance(v, bool) else v}")]
    rows = replay_text(path, "9d", *extra)
    est2 = orient.Estimator("9d", **settings)
    q = est2.update_batch(tr.t, tr.gyr, tr.acc, tr.mag)
    assert_equal_to_printed(rows, q, est2.bias, est2.incl_std, est2.heading_std, est2.flags)
    # and the settings did change the result
    assert np.max(np.abs(orient.estimate(tr.t, tr.gyr, tr.acc, tr.mag) - whole)) > 1e-4


@needs_orientd
@needs_lib
def test_gyro_mode_starts_from_q0_as_replay_from_the_truth(tmp_path):
    import orient

    path = awkward_trace(tmp_path)
    tr = orient.read_trace(path)
    est = orient.Estimator("gyro", q0=tr.quat[0])
    q = est.update_batch(tr.t, tr.gyr, tr.acc, tr.mag)
    assert_equal_to_printed(replay_text(path, "gyro"), q, est.bias, est.incl_std, est.heading_std, est.flags)
    # without a truth column replay starts from identity, as Estimator without q0
    (tmp_path / "nt").mkdir()
    path2 = awkward_trace(tmp_path / "nt", truth=False)
    est = orient.Estimator("gyro")
    q = est.update_batch(tr.t, tr.gyr, tr.acc, tr.mag)
    assert_equal_to_printed(replay_text(path2, "gyro"), q, est.bias, est.incl_std, est.heading_std, est.flags)


# --- errors ------------------------------------------------------------------------------------------------------

@needs_lib
def test_bad_input_is_a_clear_error():
    import orient

    n = 10
    t = np.arange(n) * 0.01
    g = np.zeros((n, 3))
    a = np.tile([0.0, 0.0, 9.81], (n, 1))
    with pytest.raises(ValueError, match="mode must be one of gyro, 6d, 9d"):
        orient.Estimator("10d")
    with pytest.raises(ValueError, match=r"unknown estimator setting 'tau_nope' \(known: .*tau_acc"):
        orient.Estimator(tau_nope=1)
    with pytest.raises(ValueError, match="tau_acc: .* is outside"):
        orient.Estimator(tau_acc=-1.0)
    with pytest.raises(TypeError, match="not a number"):
        orient.Estimator(tau_acc="fast")
    with pytest.raises(ValueError, match=r"gyr must have shape \(10, 3\)"):
        orient.estimate(t, g[:5], a)
    with pytest.raises(ValueError, match=r"acc must have shape \(10, 3\)"):
        orient.estimate(t, g, a[:, :2])
    g2 = g.copy()
    g2[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"gyr\[4\] .* is partly NaN"):
        orient.estimate(t, g2, a)
    t2 = t.copy()
    t2[6] = t2[5]
    with pytest.raises(ValueError, match=r"t\[6\] = .* is not after t\[5\]"):
        orient.estimate(t2, g, a)
    t3 = t.copy()
    t3[2] = np.inf
    with pytest.raises(ValueError, match=r"t\[2\] = inf is not finite"):
        orient.estimate(t3, g, a)
    est = orient.Estimator("6d")
    est.update_batch(t, g, a)
    with pytest.raises(ValueError, match="previous batch's last t"):
        est.update_batch(t, g, a)
    with pytest.raises(ValueError, match="q0 must be 4 finite numbers"):
        orient.Estimator("gyro", q0=(0, 0, 0, 0))
    # an empty batch is fine
    assert orient.estimate(t[:0], g[:0], a[:0]).shape == (0, 4)
    # a non-finite sensor value is flagged, not integrated (the contract), and the output stays finite
    g3 = g.copy()
    g3[3] = [np.inf, 0, 0]
    est = orient.Estimator("6d")
    q = est.update_batch(t, g3, a)
    assert np.isfinite(q).all() and est.flags[3] & orient.estimator.FLAGS["BAD_INPUT"]
    assert sorted(orient.Estimator.setting_names())[:1] and "tau_acc" in orient.Estimator.setting_names()


def test_missing_library_says_what_and_how(monkeypatch, tmp_path):
    import orient.estimator as oe

    monkeypatch.setattr(oe, "_lib", None)
    monkeypatch.setattr(oe, "_lib_path", None)
    monkeypatch.setenv("ORIENT_LIB", str(tmp_path / "nowhere" / "liborient_capi.so"))
    with pytest.raises(oe.EstimatorUnavailable, match=r"none was found; looked for: .*nowhere.*ORIENT_LIB.*"
                                                      r"pip install ./host.*orient_capi"):
        oe.Estimator("9d")
    bogus = tmp_path / "liborient_capi.so"
    bogus.write_bytes(b"not a library")
    monkeypatch.setenv("ORIENT_LIB", str(bogus))
    with pytest.raises(oe.EstimatorUnavailable, match="is not a usable Orient core library"):
        oe.Estimator("9d")


def test_flag_bits_match_the_c_header():
    from orient.estimator import FLAGS

    text = (REPO / "firmware" / "core" / "include" / "orient" / "ahrs.h").read_text()
    found = dict((k, 1 << int(b)) for k, b in re.findall(r"ORIENT_AHRS_(\w+)\s*=\s*1u\s*<<\s*(\d+)", text))
    assert found == FLAGS


def test_import_is_light_and_names_resolve():
    code = ("import sys, orient; assert 'numpy' not in sys.modules, 'import orient pulled numpy'; "
            "assert callable(orient.read_trace) and callable(orient.read_log) and callable(orient.estimate); "
            "assert orient.Estimator.__name__ == 'Estimator'; print(orient.__version__)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == (REPO / "VERSION").read_text().strip()
