# SPDX-License-Identifier: MIT
"""imusim: generator statistics match the sensor model, truth matches the gyro, importers, Allan tools and CLI."""
import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from orient.rotation import quat_angle_between, quat_conj, quat_exp, quat_log, quat_mul, quat_rotate
from orient.trace import read_trace, write_trace

from imusim.allan import allan_deviation, analyse_trace, fit_noise
from imusim.cli import main
from imusim.generate import EARTH_FIELD, G_UP, generate
from imusim.motion import SCENARIOS, make_scenario
from imusim.sensor import DEG, PRESETS, flicker_allan_deviation, load_preset, noise_free_preset

REPO = Path(__file__).resolve().parents[2]
DATASETS = REPO.parent / "shared" / "datasets"
BROAD = DATASETS / "broad" / "02_undisturbed_slow_rotation_B.hdf5"
UNTRUTHED = DATASETS / "untruthed"
needs_data = pytest.mark.skipif(not DATASETS.is_dir(), reason=f"shared datasets not found at {DATASETS}")


def _integrate(trace):
    """Strapdown exp-map integration of the gyro from the first truth sample, with the actual time steps."""
    q = trace.quat[0]
    out = [q]
    dts = np.diff(trace.t)
    # Vectorised: the products must run in order, but exp of all steps at once.
    steps = quat_exp(trace.gyr[1:] * dts[:, None])
    for s in steps:
        q = quat_mul(q, s)
        out.append(q)
    return np.array(out)


def _cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _quiet_preset(**over):
    """The noise-free sensor with selected terms switched on."""
    p = noise_free_preset()
    for key, spec in over.items():
        p[key].update(spec)
    return p


# --- truth and gyro ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("scenario", ["constant_rate", "coning", "random", "fast_turns", "walking", "rest",
                                      "handheld", "vibration"])
def test_interval_average_gyro_integrates_to_truth_exactly(scenario):
    params = {"dps": 1900.0, "ax": 1.0, "ay": -2.0, "az": 0.5} if scenario == "constant_rate" else None
    tr = generate(scenario, "noise_free", 50.0 if scenario != "vibration" else 400.0, 20.0, seed=4, params=params)
    err = quat_angle_between(_integrate(tr), tr.quat)
    assert np.max(err) < 1e-10, f"{scenario}: {np.max(err)} rad"


def test_exactness_survives_the_file_and_jitter(tmp_path):
    tr = generate("random", "noise_free", 100.0, 20.0, seed=2, jitter_s=0.001, drop_prob=0.0)
    assert np.std(np.diff(tr.t)) > 2e-4  # the jitter is really there
    p = tmp_path / "nf.csv"
    write_trace(p, tr, exact=True)
    back = read_trace(p)
    assert np.max(quat_angle_between(_integrate(back), back.quat)) < 1e-10


def test_instantaneous_gyro_has_the_integration_error_of_the_sample_rate():
    errs = []
    for rate in (100.0, 200.0, 400.0):
        tr = generate("coning", "noise_free", rate, 10.0, seed=1, gyro_model="instant")
        errs.append(np.max(quat_angle_between(_integrate(tr), tr.quat)))
    # First-order in dt for a rectangle rule with a non-commuting (coning) rate: halving dt about halves the error.
    assert errs[0] > 1.6 * errs[1] > 1.6 * 1.6 * errs[2] > 0
    assert errs[2] < math.radians(0.5)


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_body_rate_is_the_derivative_of_truth(scenario):
    m = make_scenario(scenario, 20.0, np.random.default_rng(7))
    t = np.linspace(0.0, 5.0, 100_001)
    q = m.orientation(t)
    dt = t[1] - t[0]
    w_num = quat_log(quat_mul(quat_conj(q[:-1]), q[1:])) / dt
    w = m.body_rate(0.5 * (t[1:] + t[:-1]))
    scale = max(1.0, np.max(np.abs(w)))
    tol = 1e-2 if scenario == "vibration" else 1e-4  # midpoint rule error ~ (w dt)^2, largest for 120 Hz vibration
    assert np.max(np.abs(w_num - w)) < tol * scale


def test_accelerometer_and_magnetometer_are_world_vectors_in_the_body_frame():
    tr = generate("walking", "noise_free", 100.0, 10.0, seed=3)
    m = make_scenario("walking", 10.0, np.random.default_rng(np.random.SeedSequence(3).spawn(6)[0]))
    a_world = m.acc_world(tr.t)
    np.testing.assert_allclose(quat_rotate(tr.quat, tr.acc), a_world + G_UP, atol=1e-12)
    np.testing.assert_allclose(quat_rotate(tr.quat, tr.mag), np.broadcast_to(EARTH_FIELD, tr.mag.shape), atol=1e-12)
    assert np.abs(a_world).max() > 1.0  # walking has linear accelerations
    level = generate("static", "noise_free", 50.0, 1.0, params={"roll_deg": 0, "pitch_deg": 0, "yaw_deg": 0})
    np.testing.assert_allclose(level.acc, np.broadcast_to([0, 0, 9.80665], level.acc.shape), atol=1e-12)
    np.testing.assert_allclose(level.mag, np.broadcast_to([0, 20, -45], level.mag.shape), atol=1e-12)


def test_magnetic_disturbance_only_inside_its_window():
    tr = generate("mag_disturbance", "noise_free", 100.0, 20.0, seed=1, params={"field_ut": 30.0})
    on, off = (float(x) for x in tr.meta["mag_disturbance_s"].split(","))
    extra = np.linalg.norm(quat_rotate(tr.quat, tr.mag) - np.array(EARTH_FIELD), axis=1)
    inside = (tr.t > on + 0.5) & (tr.t < off - 0.5)
    outside = (tr.t < on) | (tr.t > off)
    np.testing.assert_allclose(extra[inside], 30.0, rtol=1e-9)
    assert np.max(extra[outside]) < 1e-9


def test_fast_turns_reach_the_requested_peak_rate():
    tr = generate("fast_turns", "noise_free", 1000.0, 6.0, seed=1, gyro_model="instant", params={"peak_dps": 1500})
    assert np.degrees(np.max(np.linalg.norm(tr.gyr, axis=1))) == pytest.approx(1500, rel=0.25)


def test_too_low_a_rate_for_the_motion_is_refused():
    with pytest.raises(ValueError, match="degrees between samples"):
        generate("constant_rate", "noise_free", 10.0, 2.0, params={"dps": 1900})


# --- sensor model statistics ---------------------------------------------------------------------------------

def test_noise_density_and_bias_random_walk_recovered_by_allan():
    nd_g, nd_a, k_g = 0.01 * DEG, 300e-6 * 9.80665, 2e-4
    p = _quiet_preset(gyro={"noise_density": nd_g, "bias_rw": k_g}, accel={"noise_density": nd_a})
    tr = generate("static", p, 100.0, 600.0, seed=11)
    res = analyse_trace(tr)
    for f in res["gyro_fit"]:
        assert f.noise_density == pytest.approx(nd_g, rel=0.1)
        assert f.bias_rw == pytest.approx(k_g, rel=0.35)
    for f in res["accel_fit"]:
        assert f.noise_density == pytest.approx(nd_a, rel=0.1)
        assert not math.isfinite(f.bias_rw)  # no random walk configured: the tail never turns up
        assert f.bias_instability < nd_a  # pure white noise: the curve keeps falling


def test_bias_instability_gives_the_flicker_floor_and_fit_reproduces_it():
    B = 5e-5
    N = 2e-5
    p = _quiet_preset(gyro={"noise_density": N, "bias_instability": B, "bias_instability_tau": [1.0, 1000.0]},
                      accel={"noise_density": 1e-3})
    tr = generate("static", p, 20.0, 1800.0, seed=3)
    res = analyse_trace(tr)
    tau = res["tau"]
    flat = (tau >= 10.0) & (tau <= 100.0)  # flicker dominates here: N / sqrt(tau) <= 0.2 * 0.664 B
    floor = np.asarray(res["gyro"])[flat]
    assert np.median(floor) == pytest.approx(0.664 * B, rel=0.2)
    model = np.sqrt(N**2 / tau + flicker_allan_deviation(B, (1.0, 1000.0), tau) ** 2)
    short = tau <= 100.0  # enough clusters for a good estimate
    np.testing.assert_allclose(np.asarray(res["gyro"])[short], np.broadcast_to(model[short, None], (short.sum(), 3)),
                               rtol=0.25)
    for f in res["gyro_fit"]:
        assert f.bias_instability == pytest.approx(B, rel=0.35)
    from imusim.fit import fit_preset

    again = analyse_trace(generate("static", fit_preset(tr), 20.0, 1800.0, seed=4))
    for fa, fb in zip(res["gyro_fit"], again["gyro_fit"]):
        assert fb.noise_density == pytest.approx(fa.noise_density, rel=0.1)
        assert fb.bias_instability == pytest.approx(fa.bias_instability, rel=0.35)


def test_allan_of_white_noise_follows_minus_half_slope():
    rng = np.random.default_rng(0)
    y = rng.normal(size=(100_000, 1)) * 0.5  # sigma 0.5 at 100 Hz -> N = 0.05
    tau, adev = allan_deviation(y, 0.01)
    short = tau <= 10.0  # >= 100 independent clusters: the estimate is good to a few per cent there
    np.testing.assert_allclose(adev[short, 0] * np.sqrt(tau[short]), 0.05, rtol=0.1)
    assert fit_noise(tau, adev[:, 0]).noise_density == pytest.approx(0.05, rel=0.05)


def test_constant_bias_scale_and_misalignment_as_configured():
    bias = [0.01, -0.02, 0.03]
    scale = [0.02, -0.01, 0.005]
    mis = [[1.0, 0.01, -0.02], [0.0, 1.0, 0.015], [0.005, -0.01, 1.0]]
    p = _quiet_preset(gyro={"bias": bias, "scale": scale, "misalignment": mis},
                      accel={"bias": [0.1, 0.2, -0.3]}, mag={"hard_iron": [5.0, -3.0, 2.0]})
    tr = generate("random", p, 100.0, 5.0, seed=1)
    ideal = generate("random", "noise_free", 100.0, 5.0, seed=1)
    T = np.diag(1 + np.array(scale)) @ np.array(mis)
    np.testing.assert_allclose(tr.gyr, ideal.gyr @ T.T + bias, atol=1e-12)
    np.testing.assert_allclose(tr.acc, ideal.acc + [0.1, 0.2, -0.3], atol=1e-12)
    np.testing.assert_allclose(tr.mag, ideal.mag + [5.0, -3.0, 2.0], atol=1e-12)
    sensor = json.loads(tr.meta["sensor"])
    np.testing.assert_allclose(sensor["gyro"]["matrix"], T)
    np.testing.assert_allclose(sensor["gyro"]["bias"], bias)


def test_quantization_and_saturation_as_configured():
    tr = generate("constant_rate", "mpu9250", 200.0, 2.0, seed=1, params={"dps": 2500, "ax": 0, "ay": 0, "az": 1})
    lsb = load_preset("mpu9250")["gyro"]["lsb"]
    counts = tr.gyr / lsb
    np.testing.assert_allclose(counts, np.rint(counts), atol=1e-6)  # multiples of the LSB
    assert counts.max() == pytest.approx(32767) and np.sum(np.isclose(counts[:, 2], 32767)) > 0.9 * len(tr)
    acc_lsb = load_preset("mpu9250")["accel"]["lsb"]
    np.testing.assert_allclose(tr.acc / acc_lsb, np.rint(tr.acc / acc_lsb), atol=1e-6)
    mag = tr.mag[np.isfinite(tr.mag[:, 0])]
    np.testing.assert_allclose(mag / 0.15, np.rint(mag / 0.15), atol=1e-6)
    neg = generate("constant_rate", "mpu9250", 200.0, 1.0, seed=1, params={"dps": -2500, "ax": 0, "ay": 0, "az": 1})
    assert (neg.gyr[:, 2] / lsb).min() == pytest.approx(-32768)


def test_noise_and_bias_tolerances_of_a_part_preset():
    tr = generate("static", "mpu9250", 100.0, 60.0, seed=5)
    spec = load_preset("mpu9250")["gyro"]
    sensor = json.loads(tr.meta["sensor"])
    assert np.all(np.abs(sensor["gyro"]["bias"]) <= spec["bias_tol"])
    np.testing.assert_allclose(sensor["gyro"]["noise_std"], spec["noise_density"] * 10.0)  # N sqrt(100 Hz)
    m = np.array(sensor["gyro"]["matrix"])
    assert np.all(np.abs(np.diag(m) - 1) <= spec["scale_tol"] * 1.03)
    # At rest: the mean gyro is the realised bias (random walk and noise are small over 60 s).
    np.testing.assert_allclose(tr.gyr.mean(axis=0), sensor["gyro"]["bias"], atol=1e-3)
    hp = generate("static", "lsm6dso", 100.0, 10.0, seed=5)
    assert np.std(hp.gyr - hp.gyr.mean(0), axis=0).max() < np.std(tr.gyr - tr.gyr.mean(0), axis=0).min()


def test_slow_magnetometer_leaves_empty_fields():
    tr = generate("random", "lsm6dso", 200.0, 10.0, seed=1)  # LIS3MDL at 80 Hz
    have = np.isfinite(tr.mag).all(axis=1)
    assert np.array_equal(have, np.isfinite(tr.mag).any(axis=1))
    assert have.mean() == pytest.approx(80 / 200, abs=0.01)
    gaps = np.diff(tr.t[have])  # 12.5 ms magnetometer period on a 5 ms grid: 10 and 15 ms
    assert gaps.max() <= 1 / 80 + 1 / 200 + 1e-9 and gaps.min() >= 1 / 80 - 1 / 200 - 1e-9
    tr2 = generate("random", "mpu9250", 100.0, 5.0, seed=1, mag_rate_hz=10.0)
    assert np.isfinite(tr2.mag[:, 0]).sum() == 50


def test_soft_iron_and_random_hard_iron_within_tolerance():
    si = [[1.05, 0.02, 0.0], [0.02, 0.97, -0.01], [0.0, -0.01, 1.01]]
    p = _quiet_preset(mag={"soft_iron": si, "hard_iron": [1.0, 2.0, 3.0]})
    tr = generate("random", p, 50.0, 5.0, seed=1)
    ideal = generate("random", "noise_free", 50.0, 5.0, seed=1)
    np.testing.assert_allclose(tr.mag, ideal.mag @ np.array(si).T + [1.0, 2.0, 3.0], atol=1e-12)
    drawn = json.loads(generate("static", "mpu9250", 50.0, 1.0, seed=9).meta["sensor"])["mag"]
    spec = load_preset("mpu9250")["mag"]
    assert np.all(np.abs(drawn["bias"]) <= spec["hard_iron_tol"])
    m = np.array(drawn["matrix"])
    np.testing.assert_allclose(m, m.T)  # soft iron is symmetric
    assert np.all(np.abs(m - np.eye(3)) <= spec["soft_iron_tol"])


def test_jitter_never_reorders_time():
    tr = generate("static", "mpu9250", 100.0, 5.0, seed=1, jitter_s=1.0)  # absurd jitter: clipped to 0.3 steps
    steps = np.diff(tr.t)
    assert steps.min() >= 0.4 * 0.01 - 1e-12 and steps.max() <= 1.6 * 0.01 + 1e-12


def test_dropped_samples_leave_gaps():
    tr = generate("random", "mpu9250", 100.0, 60.0, seed=1, drop_prob=0.1)
    dropped = 6000 - len(tr)
    assert dropped == int(tr.meta["dropped"])
    assert 450 < dropped < 750
    assert np.sum(np.diff(tr.t) > 0.015) > 400


def test_seeded_reproducibility():
    a = generate("handheld", "lsm6dso", 100.0, 5.0, seed=42, jitter_s=1e-4, drop_prob=0.01)
    b = generate("handheld", "lsm6dso", 100.0, 5.0, seed=42, jitter_s=1e-4, drop_prob=0.01)
    c = generate("handheld", "lsm6dso", 100.0, 5.0, seed=43, jitter_s=1e-4, drop_prob=0.01)
    for x, y in ((a.t, b.t), (a.gyr, b.gyr), (a.acc, b.acc), (a.mag, b.mag), (a.quat, b.quat)):
        assert np.array_equal(x, y, equal_nan=True)
    assert not np.array_equal(a.gyr[:100], c.gyr[:100])
    assert a.meta == b.meta


def test_bad_generator_arguments_are_clear():
    with pytest.raises(ValueError, match="unknown scenario 'spin'"):
        generate("spin", "mpu9250", 100.0, 1.0)
    with pytest.raises(ValueError, match="unknown preset 'bmi160'"):
        generate("static", "bmi160", 100.0, 1.0)
    with pytest.raises(ValueError, match="has no parameter speed"):
        generate("coning", "mpu9250", 100.0, 1.0, params={"speed": 1})
    with pytest.raises(ValueError, match="rate must be a positive"):
        generate("static", "mpu9250", -5.0, 1.0)
    with pytest.raises(ValueError, match=r"drop probability must be in \[0, 1\)"):
        generate("static", "mpu9250", 100.0, 1.0, drop_prob=1.5)


# --- importers -----------------------------------------------------------------------------------------------

@needs_data
def test_import_broad_round_trip(tmp_path):
    import h5py

    from imusim.importers import import_broad

    tr = import_broad(BROAD)
    out = tmp_path / "broad.csv"
    rc, _, err = _cli(["import", "broad", str(BROAD), "-o", str(out)])
    assert rc == 0, err
    back = read_trace(out)
    with h5py.File(BROAD, "r") as f:
        rate = float(f.attrs["sampling_rate"])
        raw = {k: f[k][()] for k in ("imu_gyr", "imu_acc", "imu_mag", "opt_quat", "movement")}
    n = raw["imu_gyr"].shape[0]
    assert len(tr) == len(back) == n
    np.testing.assert_array_equal(tr.t, np.arange(n) / rate)
    np.testing.assert_allclose(back.t, np.arange(n) / rate, rtol=0, atol=1e-12)
    for got, key in ((back.gyr, "imu_gyr"), (back.acc, "imu_acc"), (back.mag, "imu_mag"), (back.quat, "opt_quat")):
        np.testing.assert_allclose(got, raw[key], rtol=1e-8, atol=1e-12)  # NaN where lost, same places
    assert np.array_equal(back.moving, raw["movement"].astype(bool))
    assert float(back.meta["rate_hz"]) == pytest.approx(rate)
    assert "BROAD" in back.meta["source"]


@needs_data
def test_import_segment(tmp_path):
    """--start/--end keep the samples of that time window, unchanged and in the recording's own t; a window with
    no samples is a clear error."""
    from imusim.importers import import_broad

    full = import_broad(BROAD)
    out = tmp_path / "seg.csv"
    rc, _, err = _cli(["import", "broad", str(BROAD), "--start", "10", "--end", "12", "-o", str(out)])
    assert rc == 0, err
    seg = read_trace(out)
    keep = (full.t >= 10) & (full.t <= 12)
    np.testing.assert_allclose(seg.t, full.t[keep], atol=1e-12)
    np.testing.assert_allclose(seg.gyr, full.gyr[keep], rtol=1e-8)
    rc, _, err = _cli(["import", "broad", str(BROAD), "--start", "5000", "-o", str(tmp_path / "none.csv")])
    assert rc != 0 and "only 0 samples" in err and "Traceback" not in err


@needs_data
def test_import_untruthed_recordings():
    from imusim.importers import import_fusion_csv, import_vqf_npz

    fu = import_fusion_csv(UNTRUTHED / "fusion_sensor_data.csv")
    raw = np.loadtxt(UNTRUTHED / "fusion_sensor_data.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(fu.gyr, np.radians(raw[:, 1:4]))
    np.testing.assert_allclose(fu.acc, raw[:, 4:7] * 9.80665)
    np.testing.assert_allclose(fu.mag, raw[:, 7:10])
    np.testing.assert_array_equal(fu.t, raw[:, 0])
    assert np.linalg.norm(fu.acc[:50].mean(0)) == pytest.approx(9.8, abs=0.3)  # now in m/s²
    assert fu.quat is None
    vq = import_vqf_npz(UNTRUTHED / "vqf_imu_data.npz")
    d = np.load(UNTRUTHED / "vqf_imu_data.npz")
    np.testing.assert_array_equal(vq.gyr, d["gyr"].astype(float))
    np.testing.assert_array_equal(vq.mag, d["mag"].astype(float))
    assert vq.rate_hz == pytest.approx(float(d["sampling_rate"]))


def test_importer_errors_name_the_file(tmp_path):
    from imusim.importers import DatasetError, import_broad, import_fusion_csv

    bad = tmp_path / "bad.hdf5"
    bad.write_text("not hdf5")
    with pytest.raises(DatasetError, match=r"bad\.hdf5: cannot open as HDF5"):
        import_broad(bad)
    import h5py

    half = tmp_path / "half.hdf5"
    with h5py.File(half, "w") as f:
        f["imu_gyr"] = np.zeros((3, 3))
    with pytest.raises(DatasetError, match=r"half\.hdf5: not a BROAD trial: missing dataset\(s\) imu_acc"):
        import_broad(half)
    csv = tmp_path / "f.csv"
    csv.write_text("Time (s),x\n0,1\n")
    with pytest.raises(DatasetError, match=r"f\.csv:1: not a Fusion sensor CSV: no column 'Gyroscope X"):
        import_fusion_csv(csv)


# --- CLI -----------------------------------------------------------------------------------------------------

def test_cli_generate_allan_fit_generate(tmp_path):
    t1, preset, t2 = tmp_path / "rest.csv", tmp_path / "fit.json", tmp_path / "again.csv"
    rc, _, err = _cli(["generate", "static", "--preset", "lsm6dso", "--rate", "100", "--duration", "150",
                       "--seed", "3", "-o", str(t1)])
    assert rc == 0, err
    rc, out, err = _cli(["allan", str(t1), "-o", str(tmp_path / "allan.png")])
    assert rc == 0, err
    assert "noise density" in out and "rad/s/rtHz" in out and "ug/rtHz" in out and "deg/h" in out
    assert len([ln for ln in out.splitlines() if ln.startswith(("gyro ", "accel "))]) == 6
    assert (tmp_path / "allan.png").stat().st_size > 10_000
    rc, _, err = _cli(["fit", str(t1), "-o", str(preset)])
    assert rc == 0, err
    fitted = json.loads(preset.read_text())
    rc, _, err = _cli(["generate", "static", "--preset", str(preset), "--rate", "100", "--duration", "150",
                       "--seed", "4", "-o", str(t2)])
    assert rc == 0, err
    a, b = analyse_trace(read_trace(t1)), analyse_trace(read_trace(t2))
    for key in ("gyro_fit", "accel_fit"):
        for fa, fb in zip(a[key], b[key]):
            assert fb.noise_density == pytest.approx(fa.noise_density, rel=0.1)
    assert len(fitted["gyro"]["noise_density"]) == 3


def test_cli_plot_writes_a_non_blank_png(tmp_path):
    import matplotlib.image as mpimg

    t = tmp_path / "t.csv"
    png = tmp_path / "t.png"
    assert _cli(["generate", "rest", "--rate", "100", "--duration", "12", "-o", str(t)])[0] == 0
    rc, _, err = _cli(["plot", str(t), "-o", str(png)])
    assert rc == 0, err
    img = mpimg.imread(png)
    assert img.shape[0] > 300 and img.shape[1] > 600
    assert img[..., :3].std() > 0.05  # not blank


def test_cli_help_lists_scenarios_and_presets():
    for argv in (["--help"], ["generate", "--help"]):
        with pytest.raises(SystemExit) as e:
            _cli(argv)
        assert e.value.code == 0
    import contextlib

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
        main(["generate", "--help"])
    text = buf.getvalue()
    for name in list(SCENARIOS) + list(PRESETS):
        assert name in text


def test_cli_errors_are_one_line_with_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,zz,0,0,0,9.8\n")
    rc, _, err = _cli(["allan", str(bad)])
    assert rc == 2 and f"{bad}:3: column 'gy': 'zz' is not a number" in err and err.count("\n") == 1
    rc, _, err = _cli(["generate", "warp", "-o", str(tmp_path / "x.csv")])
    assert rc == 2 and "unknown scenario 'warp'" in err
    rc, _, err = _cli(["generate", "coning", "--param", "cone_deg", "-o", str(tmp_path / "x.csv")])
    assert rc == 2 and "expected KEY=VALUE" in err
    rc, _, err = _cli(["import", "broad", str(tmp_path / "none.hdf5"), "-o", str(tmp_path / "x.csv")])
    assert rc == 2 and "none.hdf5" in err
    (tmp_path / "p.json").write_text('{"gyro": {"noise_density": [1, 2]}}')
    rc, _, err = _cli(["generate", "static", "--preset", str(tmp_path / "p.json"), "-o", str(tmp_path / "x.csv")])
    assert rc == 2 and "'gyro.noise_density' has shape (2,)" in err


def test_cli_gyro_bias_flag_and_allan_segment(tmp_path):
    t = tmp_path / "b.csv"
    rc, _, err = _cli(["generate", "static", "--noise-free", "--gyro-bias", "0.01,0,-0.02", "--duration", "20",
                       "-o", str(t)])
    assert rc == 0, err
    tr = read_trace(t)
    np.testing.assert_allclose(tr.gyr, np.broadcast_to([0.01, 0.0, -0.02], tr.gyr.shape), atol=1e-15)
    rc, out, err = _cli(["allan", str(t), "--start", "5", "--end", "15"])
    assert rc == 2 and "gyro x, y, z: the signal is constant" in err  # noise-free: nothing to fit, said clearly
    t2 = tmp_path / "n.csv"
    assert _cli(["generate", "static", "--duration", "20", "-o", str(t2)])[0] == 0
    rc, out, err = _cli(["allan", str(t2), "--start", "5", "--end", "15"])
    assert rc == 0, err
    assert "1001 samples" in out
    rc, _, err = _cli(["allan", str(t2), "--start", "5", "--end", "5.1"])
    assert rc == 2 and "samples between t = 5 and 5.1 s" in err


@needs_data
@pytest.mark.parametrize("kind,name", [("fusion", "fusion_sensor_data.csv"), ("vqf", "vqf_imu_data.npz")])
def test_cli_import_untruthed(tmp_path, kind, name):
    out = tmp_path / f"{kind}.csv"
    rc, _, err = _cli(["import", kind, str(UNTRUTHED / name), "-o", str(out)])
    assert rc == 0, err
    tr = read_trace(out)
    assert len(tr) > 13000 and tr.quat is None and tr.mag is not None
    assert 9.0 < np.median(np.linalg.norm(tr.acc, axis=1)) < 10.6  # m/s², whatever the source unit was
    assert np.median(np.linalg.norm(tr.gyr, axis=1)) < 2.0  # rad/s, not deg/s


def test_vqf_importer_errors(tmp_path):
    from imusim.importers import DatasetError, import_vqf_npz

    p = tmp_path / "x.npz"
    np.savez(p, gyr=np.zeros((5, 3)), sampling_rate=100.0)
    with pytest.raises(DatasetError, match=r"x\.npz: not VQF IMU data: missing array\(s\) acc"):
        import_vqf_npz(p)
    np.savez(p, gyr=np.zeros((5, 3)), acc=np.zeros((4, 3)), sampling_rate=100.0)
    with pytest.raises(DatasetError, match=r"x\.npz: 'acc' has shape \(4, 3\), expected \(5, 3\)"):
        import_vqf_npz(p)


def test_generated_trace_replays_through_orientd(tmp_path):
    """The C trace reader takes what imusim writes: orientd --replay --mode gyro on noise-free output follows the
    truth (float32 core: to about 1e-3 degrees over 20 s) with one output row per sample."""
    import os
    import subprocess

    orientd = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build")) / "orientd"
    if not os.access(orientd, os.X_OK):
        pytest.skip(f"orientd is not built at {orientd} (build the tree, or set ORIENT_BUILD_DIR)")
    trace = tmp_path / "nf.csv"
    assert _cli(["generate", "random", "--noise-free", "--rate", "100", "--duration", "20", "--mag-rate", "25",
                 "--jitter", "0.001", "-o", str(trace)])[0] == 0  # no drops: a lost sample's rotation is lost
    proc = subprocess.run([str(orientd), "--replay", str(trace), "--mode", "gyro"], capture_output=True, text=True,
                          timeout=60)
    if proc.returncode != 0 and "not part of this build" in proc.stderr:
        pytest.skip(f"this orientd has no --replay: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    q = np.loadtxt(io.StringIO(proc.stdout), delimiter=",", skiprows=1, usecols=(1, 2, 3, 4), ndmin=2)
    tr = read_trace(trace)
    assert q.shape == (len(tr), 4)
    assert np.degrees(np.max(quat_angle_between(q, tr.quat))) < 0.01
