#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Accuracy on three sensor families with one parameter set: BROAD, Inria phones, simulated scenarios.

Issue 10, benchmark 1 (and 2 with --leave-one-out; issue 13's offline target with --offline). Per family it prints
the mean 9D total RMSE and the mean 6D inclination RMSE (degrees) of Orient (``orientd --replay TRACE --mode
9d|6d [--set NAME=VALUE]...``), VQF (defaults), Fusion and Madgwick (``bench_broad.py``'s runners and settings,
NWU->ENU converted there), the Orient / VQF ratios of those means, the worst single-trial Orient / VQF 9D total
ratio, and how often Orient's reported std covers its error (a 1-sigma bound should hold on ~68 % of samples for
the heading, a scalar; on 1 - exp(-1) = 63 % for the inclination, whose error is the magnitude of a two-axis tilt
and whose std is that magnitude's RMS).

Scoring is ``orient.evaluate`` (../shared/datasets/README.md: ``e = q_est (x) q_truth^-1``, RMS over the rows
marked moving with finite truth, no heading alignment), the same for every estimator and family:
- BROAD: the 12 trials of ../shared/datasets/broad, converted once with ``imusim import broad`` (bench_broad.convert);
- Inria: the 12 phone trials of ../shared/datasets/inria (trace CSVs already; scored where ``moving`` = 1);
- sim: ``imusim generate`` scenarios (SIM_SCENARIOS below) over seeds 0..N-1 (``--seeds``, default 5), scored over
  all samples: a phone-class preset with a large turn-on gyro bias from a moving start, 50 and 25 Hz magnetometers,
  added fields of 5-30 % of the Earth field, gaps of 0.3-2 s, 5 Hz and 1 kHz sampling.
Peers get the magnetometer's last sample where a slower magnetometer left a row empty (they take one rate).

Everything that does not depend on Orient's settings is cached under ``--cache`` (default ``$ORIENT_CACHE`` or
/tmp/orient-bench-cache): converted BROAD traces, generated simulated traces (file names carry a hash of the
scenario and of imusim's generator, motion and sensor sources, so a changed generator regenerates), each trace's truth, and the peers' scores
(keyed by the trace's SHA-1 and the peers' versions). A re-run for other Orient settings only replays Orient.

Leave-one-out (``--leave-one-out``): over a small declared grid of estimator settings (``--grid NAME=V1,V2,...``,
repeatable; default LOO_GRID, restricted to the names orientd knows at run time), each setting varied alone with
the others at their defaults (``--grid-mode axes``, default) or all combinations (``product``), the candidate with
the lowest mean of score / default-score over two families (9D total and 6D inclination alike) is chosen and the
third family is scored with it, for each of the three choices.

Usage: bench/bench_families.py [--families broad,inria,sim] [--set NAME=VALUE]... [--jobs 2] [--quick]
       [--cache DIR] [--no-peers] [--seeds N] [--build DIR | --orientd PATH] [--trials] [--offline]
       [--leave-one-out [--grid NAME=V1,V2,...]... [--grid-mode axes|product]]
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_broad import convert, missing_peers, run_fusion, run_madgwick, run_vqf  # noqa: E402
from bench_sim_accuracy import hold_last  # noqa: E402

from orient.evaluate import errors, score  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "datasets"
FAMILIES = ("broad", "inria", "sim")
PEERS = ("VQF", "Fusion", "Madgwick")
EARTH_FIELD_UT = float(np.hypot(20.0, 45.0))  # imusim's default world field, (0, 20, -45) uT
QUICK_TRIALS = {"broad": ("02", "07", "15", "30"),
                "inria": ("Guillaume_Nexus5_NoDist_Texting", "Jakob_iPhone4S_Dist_Texting",
                          "Thibaud_iPhone5_Dist_Phoning", "Jakob_Nexus5_NoDist_RunningHand")}
QUICK_SEEDS = 2

# Simulated scenarios: (name, imusim.generate keywords, extra). Seeds 0..N-1 each. "field_frac" cycles through the
# listed fractions of the Earth field by seed (the added field's magnitude); "gaps" = (count, shortest s, longest s)
# of rows cut out (a FIFO overflow: the gyro sample after a gap covers only its own interval).
SIM_SCENARIOS: List[Tuple[str, dict, dict]] = [
    ("phone handheld", dict(scenario="handheld", preset="phone", rate_hz=100.0, duration_s=60.0), {}),
    ("phone walking, mag 25 Hz", dict(scenario="walking", preset="phone", rate_hz=100.0, duration_s=60.0,
                                      mag_rate_hz=25.0), {}),
    ("handheld 100 Hz", dict(scenario="handheld", preset="mpu9250-calibrated", rate_hz=100.0, duration_s=60.0), {}),
    ("field +5..30 %", dict(scenario="mag_disturbance", preset="mpu9250-calibrated", rate_hz=100.0,
                            duration_s=60.0), {"field_frac": (0.05, 0.10, 0.15, 0.20, 0.30)}),
    ("gaps 0.3-2 s", dict(scenario="handheld", preset="mpu9250-calibrated", rate_hz=200.0, duration_s=60.0),
     {"gaps": (3, 0.3, 2.0)}),
    ("5 Hz", dict(scenario="handheld", preset="mpu9250-calibrated", rate_hz=5.0, duration_s=120.0), {}),
    ("1 kHz", dict(scenario="random", preset="mpu9250-calibrated", rate_hz=1000.0, duration_s=30.0,
                   params={"max_dps": 300.0}), {}),
]

# Leave-one-out candidates: a few key settings (names of firmware/app/ahrs_params.c), kept when orientd knows them.
LOO_GRID: Dict[str, List[str]] = {
    "tau_acc": ["1.5", "4"],  # default 2.5 s
    "gyr_noise": ["0.00006", "0.0005"],  # default 0.00017 rad/s/sqrt(Hz)
    "mag_noise": ["0.003", "0.03"],  # default 0.01
    "mag_floor": ["0.02", "0.1"],  # default 0.05
    "tau_mag": ["10", "50"],  # (the complementary heading filter's, where it exists)
}


# ---------------------------------------------------------------------------------------------------------------
# Trials and caches

@dataclass
class Trial:
    family: str
    name: str
    path: Path  # trace CSV (made by prepare() when missing)
    make: Optional[dict] = None  # how to make it: {"broad": hdf5} or {"sim": (kwargs, extra, seed)}


def _sha1(path: Path) -> str:
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _sim_source_hash() -> str:
    import imusim

    h = hashlib.sha1()
    for name in ("generate.py", "motion.py", "sensor.py"):  # what a generated trace depends on
        h.update((Path(imusim.__file__).parent / name).read_bytes())
    return h.hexdigest()[:10]


def list_trials(families: Sequence[str], cache: Path, seeds: int, quick: bool) -> List[Trial]:
    out: List[Trial] = []
    if "broad" in families:
        files = sorted((DATA / "broad").glob("*.hdf5"))
        if quick:
            files = [f for f in files if f.name.startswith(QUICK_TRIALS["broad"])]
        out += [Trial("broad", f.stem, cache / "broad" / (f.stem + ".csv"), {"broad": str(f)}) for f in files]
    if "inria" in families:
        files = sorted((DATA / "inria").glob("*.csv"))
        if quick:
            files = [f for f in files if f.stem in QUICK_TRIALS["inria"]]
        out += [Trial("inria", f.stem, f) for f in files]
    if "sim" in families:
        src = _sim_source_hash()
        for name, kw, extra in SIM_SCENARIOS:
            for seed in range(QUICK_SEEDS if quick else seeds):
                key = hashlib.sha1(json.dumps([kw, extra, seed, src], sort_keys=True).encode()).hexdigest()[:12]
                slug = "".join(c if c.isalnum() else "_" for c in name)
                out.append(Trial("sim", f"{name} #{seed}", cache / "sim" / f"{slug}_s{seed}_{key}.csv",
                                 {"sim": (kw, extra, seed)}))
    return out


def _make_sim(path: Path, kw: dict, extra: dict, seed: int) -> None:
    from imusim.generate import generate
    from orient.trace import Trace, write_trace

    kw = dict(kw)
    if "field_frac" in extra:
        fr = extra["field_frac"]
        kw["params"] = dict(kw.get("params") or {}, field_ut=fr[seed % len(fr)] * EARTH_FIELD_UT)
    tr = generate(seed=seed, **kw)
    if "gaps" in extra:
        count, lo, hi = extra["gaps"]
        rng = np.random.default_rng([seed, 7])  # its own stream: the trace itself is what the seed gives
        keep = np.ones(len(tr), dtype=bool)
        span = tr.t[-1] - tr.t[0]
        for k in range(count):  # one gap in each of `count` equal parts of the trace (never at the very start)
            t0 = tr.t[0] + span * (k + 0.3 + 0.4 * rng.random()) / count
            keep &= ~((tr.t >= t0) & (tr.t < t0 + rng.uniform(lo, hi)))
        pick = (lambda a: None if a is None else a[keep])  # noqa: E731
        meta = dict(tr.meta, dropped=str(int(tr.meta.get("dropped", "0")) + int((~keep).sum())),
                    gaps=f"{count} gaps of {lo:g}-{hi:g} s cut out")
        tr = Trace(t=tr.t[keep], gyr=tr.gyr[keep], acc=tr.acc[keep], mag=pick(tr.mag), quat=pick(tr.quat),
                   moving=pick(tr.moving), meta=meta)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    write_trace(tmp, tr)
    tmp.replace(path)


def prepare(trial: Trial, cache: Path) -> dict:
    """Make the trace if needed; return its SHA-1, sample count, rate and the path of its cached truth."""
    if trial.make and "broad" in trial.make:
        convert(Path(trial.make["broad"]), trial.path.parent)
    elif trial.make and "sim" in trial.make and not trial.path.exists():
        _make_sim(trial.path, *trial.make["sim"])
    if not trial.path.exists():
        raise SystemExit(f"bench_families: {trial.path} is missing")
    sha = _sha1(trial.path)
    truth = cache / "truth" / f"{sha}.npz"
    if not truth.exists():
        from orient.trace import read_trace

        tr = read_trace(trial.path)
        if tr.quat is None:
            raise SystemExit(f"bench_families: {trial.path} has no truth (qw..qz columns)")
        moving = tr.moving if tr.moving is not None else np.ones(len(tr), dtype=bool)
        truth.parent.mkdir(parents=True, exist_ok=True)
        tmp = truth.with_suffix(f".tmp{os.getpid()}.npz")
        np.savez(tmp, quat=tr.quat, moving=moving, rate=tr.rate_hz)
        tmp.replace(truth)
    with np.load(truth) as z:
        return {"sha": sha, "truth": str(truth), "n": int(len(z["moving"])), "rate": float(z["rate"])}


def _peer_versions() -> str:
    from importlib.metadata import version

    return ",".join(f"{p}={version(p)}" for p in ("vqf", "imufusion", "ahrs"))


def peer_scores(trial: Trial, info: dict, cache: Path, offline: bool) -> Dict[str, List[float]]:
    """{peer: [tot9, head9, inc9, inc6]} from the cache, computing what is missing ("VQF offline" with offline)."""
    f = cache / "peers" / f"{info['sha']}.json"
    have = json.loads(f.read_text()) if f.exists() else {}
    ver = _peer_versions()
    if have.get("versions") != ver:
        have = {"versions": ver}
    want = list(PEERS) + (["VQF offline"] if offline else [])
    todo = [p for p in want if p not in have]
    if todo:
        from orient.trace import read_trace

        tr = read_trace(trial.path)
        with np.load(info["truth"]) as z:
            truth, moving = z["quat"], z["moving"]
        rate = tr.rate_hz
        mag = hold_last(tr.mag) if tr.mag is not None else np.zeros_like(tr.acc)
        gyr, acc = np.ascontiguousarray(tr.gyr), np.ascontiguousarray(tr.acc)
        for p in todo:
            if p == "VQF offline":
                from vqf import offlineVQF

                out = offlineVQF(gyr, acc, np.ascontiguousarray(mag), 1.0 / rate)
                q9, q6 = out["quat9D"], out["quat6D"]
            else:
                q9, q6 = {"VQF": run_vqf, "Fusion": run_fusion, "Madgwick": run_madgwick}[p](gyr, acc, mag, rate)
            s9, s6 = score(q9, truth, moving), score(q6, truth, moving)
            have[p] = [s9.total_deg, s9.heading_deg, s9.inclination_deg, s6.inclination_deg]
        f.parent.mkdir(parents=True, exist_ok=True)
        tmp = f.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps(have))
        tmp.replace(f)
    return {p: have[p] for p in want}


# ---------------------------------------------------------------------------------------------------------------
# Orient

def orientd_names(orientd: Path) -> List[str]:
    """The estimator settings this orientd accepts with --set (read from its usage error for an unknown name)."""
    p = subprocess.run([str(orientd), "--replay", "-", "--set", "__bench_families_list__=0"], capture_output=True,
                       text=True, stdin=subprocess.DEVNULL)
    msg = p.stderr
    if "(known:" not in msg:
        raise SystemExit(f"bench_families: cannot read the setting names from {orientd}: {msg.strip()[:300]}")
    return msg.split("(known:", 1)[1].split(")", 1)[0].split()


def run_orient(orientd: Path, trace: Path, mode: str, sets: Sequence[str], offline: bool = False
               ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quaternions (N, 4), inclination std and heading std (rad) of ``orientd --replay``."""
    import io

    cmd = [str(orientd), "--replay", str(trace), "--mode", mode]
    for s in sets:
        cmd += ["--set", s]
    if offline:
        cmd.append("--offline")
    try:
        p = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        raise RuntimeError(f"{' '.join(cmd)}: cannot run: {e}") from None
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed (status {p.returncode}): {p.stderr.strip()[:500]}")
    head, _, body = p.stdout.partition("\n")
    cols = head.split(",")
    need = ("qw", "qx", "qy", "qz", "incl_std", "heading_std")
    if any(c not in cols for c in need):
        raise RuntimeError(f"{' '.join(cmd)}: output header {head!r} lacks one of {', '.join(need)}")
    a = np.loadtxt(io.StringIO(body), delimiter=",", usecols=[cols.index(c) for c in need], ndmin=2)
    return a[:, :4], a[:, 4], a[:, 5]


def orient_scores(orientd: Path, trial: Trial, info: dict, sets: Sequence[str], offline: bool = False) -> dict:
    """Scores of one Orient configuration on one trial: tot9, head9, inc9, inc6 and std coverage fractions."""
    with np.load(info["truth"]) as z:
        truth, moving = z["quat"], z["moving"]
    t0 = time.perf_counter()
    q9, i9, h9 = run_orient(orientd, trial.path, "9d", sets, offline)
    q6, i6, _ = run_orient(orientd, trial.path, "6d", sets, offline)
    wall = time.perf_counter() - t0
    if len(q9) != len(truth) or len(q6) != len(truth):
        raise RuntimeError(f"{trial.path}: orientd wrote {len(q9)}/{len(q6)} rows for {len(truth)} samples")
    s9, s6 = score(q9, truth, moving), score(q6, truth, moving)
    mask = moving.astype(bool) & np.all(np.isfinite(truth), axis=1)
    e9, e6 = errors(q9[mask], truth[mask]), errors(q6[mask], truth[mask])
    return {"s": [s9.total_deg, s9.heading_deg, s9.inclination_deg, s6.inclination_deg],
            "cover": [float(np.mean(e9.heading <= h9[mask])), float(np.mean(e9.inclination <= i9[mask])),
                      float(np.mean(e6.inclination <= i6[mask]))],
            "wall": wall, "n": info["n"]}


# ---------------------------------------------------------------------------------------------------------------
# Work in a process pool (the module-level functions below are what the workers run)

def _job_prepare(trial: Trial, cache: Path) -> dict:
    return prepare(trial, cache)


def _job_peers(trial: Trial, info: dict, cache: Path, offline: bool) -> Dict[str, List[float]]:
    return peer_scores(trial, info, cache, offline)


def _job_orient(orientd: Path, trial: Trial, info: dict, sets: Tuple[str, ...], offline: bool) -> dict:
    return orient_scores(orientd, trial, info, sets, offline)


@dataclass
class Results:
    trials: List[Trial]
    info: List[dict]
    peers: List[Dict[str, List[float]]] = field(default_factory=list)


def fam_index(trials: Sequence[Trial], fam: str) -> List[int]:
    return [i for i, t in enumerate(trials) if t.family == fam]


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else float("nan")


def print_family(fam: str, trials: List[Trial], orient: List[dict], peers: List[Dict[str, List[float]]],
                 verbose: bool, offline_rows: Optional[List[dict]] = None) -> dict:
    """One family's block; returns its summary numbers."""
    idx = fam_index(trials, fam)
    label = {"broad": "BROAD (optical truth, 285.7 Hz)", "inria": "Inria phones (Qualisys truth, raw phone gyros)",
             "sim": "simulated (imusim, exact truth)"}[fam]
    o = np.array([orient[i]["s"] for i in idx])
    names = ["Orient"] + (list(peers[idx[0]].keys()) if peers else [])
    cols = {"Orient": o}
    if offline_rows is not None:
        names.insert(1, "Orient offline")
        cols["Orient offline"] = np.array([offline_rows[i]["s"] for i in idx])
    for n in names:
        if n not in cols:
            cols[n] = np.array([peers[i][n] for i in idx])
    print(f"\n== {label}: {len(idx)} trials" + (f" ({len(idx) // len(SIM_SCENARIOS)} seeds x "
                                                 f"{len(SIM_SCENARIOS)} scenarios)" if fam == "sim" else ""))
    if verbose:
        print(f"  {'trial':<40}" + "".join(f" | {n[:14]:>14} 9D  6D" for n in names))
        for k, i in enumerate(idx):
            print(f"  {trials[i].name[:40]:<40}" + "".join(f" | {cols[n][k, 0]:10.2f} {cols[n][k, 3]:7.2f}"
                                                          for n in names))
    w = max(len(n) for n in names) + 2
    print(f"  {'':<28}" + "".join(f"{n:>{w}}" for n in names))
    m = {n: cols[n].mean(axis=0) for n in names}
    print(f"  {'9D total RMSE (mean, deg)':<28}" + "".join(f"{m[n][0]:>{w}.3f}" for n in names))
    print(f"  {'9D heading RMSE':<28}" + "".join(f"{m[n][1]:>{w}.3f}" for n in names))
    print(f"  {'6D inclination RMSE':<28}" + "".join(f"{m[n][3]:>{w}.3f}" for n in names))
    cov = np.mean([orient[i]["cover"] for i in idx], axis=0)
    print(f"  Orient std coverage (share of samples with error <= reported 1 sigma, mean of trials; calibrated: ~68 % "
          f"heading, ~63 % inclination): heading 9D {100 * cov[0]:.0f} %, inclination 9D {100 * cov[1]:.0f} %, "
          f"6D {100 * cov[2]:.0f} %")
    out = {"family": fam, "n": len(idx), "orient9": m["Orient"][0], "orient6": m["Orient"][3]}
    if "VQF" in m:
        r = o[:, 0] / cols["VQF"][:, 0]
        k = int(np.nanargmax(r))
        out.update(vqf9=m["VQF"][0], vqf6=m["VQF"][3], r9=_ratio(m["Orient"][0], m["VQF"][0]),
                   r6=_ratio(m["Orient"][3], m["VQF"][3]), worst=float(r[k]), worst_name=trials[idx[k]].name)
        print(f"  Orient / VQF: 9D total {out['r9']:.3f}, 6D inclination {out['r6']:.3f}; worst single trial 9D "
              f"total {out['worst']:.2f}x ({out['worst_name']}); trials above 1.5x: {int(np.sum(r > 1.5))}")
    if offline_rows is not None:
        cov = np.mean([offline_rows[i]["cover"] for i in idx], axis=0)
        print(f"  Orient offline std coverage: heading 9D {100 * cov[0]:.0f} %, inclination 9D {100 * cov[1]:.0f} %, "
              f"6D {100 * cov[2]:.0f} %")
    if offline_rows is not None and "VQF offline" in m:
        f9 = _ratio(m["Orient offline"][0], m["VQF offline"][0])
        f6 = _ratio(m["Orient offline"][3], m["VQF offline"][3])
        out.update(off9=m["Orient offline"][0], off6=m["Orient offline"][3], voff9=m["VQF offline"][0],
                   voff6=m["VQF offline"][3], rf9=f9, rf6=f6)
        print(f"  Orient offline / VQF offline: 9D total {f9:.3f}, 6D inclination {f6:.3f} (target <= 0.85 each: "
              f"{'met' if f9 <= 0.85 else 'NOT met'} / {'met' if f6 <= 0.85 else 'NOT met'})")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.split("\n")[1:]))
    ap.add_argument("--families", default=",".join(FAMILIES), help="comma-separated subset of broad,inria,sim")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="Orient estimator setting for every replay (repeatable)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--quick", action="store_true",
                    help=f"subset for iterating: 4 BROAD and 4 Inria trials, {QUICK_SEEDS} seeds per scenario")
    ap.add_argument("--seeds", type=int, default=5, help="seeds per simulated scenario (default 5)")
    ap.add_argument("--cache", default=os.environ.get("ORIENT_CACHE", "/tmp/orient-bench-cache"))
    ap.add_argument("--build", help="build directory holding orientd (default $ORIENT_BUILD_DIR or build)")
    ap.add_argument("--orientd", help="orientd binary (overrides --build)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--peers", dest="peers", action="store_true", default=True, help="run the peers (default)")
    g.add_argument("--no-peers", dest="peers", action="store_false", help="Orient alone")
    ap.add_argument("--trials", action="store_true", help="print every trial's 9D total and 6D inclination")
    ap.add_argument("--offline", action="store_true",
                    help="also orientd --replay --offline next to vqf.offlineVQF (issue 13's target)")
    ap.add_argument("--leave-one-out", action="store_true", help="generalization table over the --grid candidates")
    ap.add_argument("--grid", action="append", default=[], metavar="NAME=V1,V2,...",
                    help="leave-one-out candidate values of one setting (repeatable; default: LOO_GRID)")
    ap.add_argument("--grid-mode", choices=("axes", "product"), default="axes",
                    help="axes: vary one setting at a time (default); product: every combination")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()

    fams = [f.strip() for f in args.families.split(",") if f.strip()]
    bad = [f for f in fams if f not in FAMILIES]
    if bad or not fams:
        print(f"bench_families: unknown family {', '.join(bad) or '(none)'}; choose from {', '.join(FAMILIES)}",
              file=sys.stderr)
        return 2
    if args.jobs < 1 or args.seeds < 1:
        print("bench_families: --jobs and --seeds must be at least 1", file=sys.stderr)
        return 2
    if args.leave_one_out and len(fams) != 3:
        print("bench_families: --leave-one-out needs all three families", file=sys.stderr)
        return 2
    orientd = Path(args.orientd) if args.orientd else \
        Path(args.build or os.environ.get("ORIENT_BUILD_DIR", REPO / "build")) / "orientd"
    if not orientd.exists():
        print(f"bench_families: {orientd} not found; build it (cmake --build DIR --target orientd) and pass --build "
              f"DIR or set ORIENT_BUILD_DIR", file=sys.stderr)
        return 2
    if (args.peers or args.offline) and (msg := missing_peers("bench_families")):
        print(msg, file=sys.stderr)
        return 2
    for fam in ("broad", "inria"):
        if fam in fams and not any((DATA / fam).glob("*.hdf5" if fam == "broad" else "*.csv")):
            print(f"bench_families: no {fam} trials in {DATA / fam} (../shared/datasets next to the repository)",
                  file=sys.stderr)
            return 2
    # Replay a private copy: a rebuild of the tree during the run must not change (or remove) the binary mid-way.
    import shutil
    import tempfile

    bindir = tempfile.mkdtemp(prefix="bench-families-")
    shutil.copy2(orientd, Path(bindir) / "orientd")
    orientd_src, orientd = orientd, Path(bindir) / "orientd"
    try:
        return _main(args, fams, orientd, orientd_src, t_start)
    finally:
        shutil.rmtree(bindir, ignore_errors=True)


def _main(args, fams, orientd: Path, orientd_src: Path, t_start: float) -> int:
    names = orientd_names(orientd)
    for s in args.set:
        if "=" not in s or s.split("=", 1)[0] not in names:
            print(f"bench_families: --set {s!r}: not NAME=VALUE with a NAME orientd knows ({' '.join(names)})",
                  file=sys.stderr)
            return 2
    grid: Dict[str, List[str]] = {}
    if args.leave_one_out:
        if args.grid:
            for gspec in args.grid:
                k, _, v = gspec.partition("=")
                vals = [x for x in v.split(",") if x]
                if k not in names or not vals:
                    print(f"bench_families: --grid {gspec!r}: expected NAME=V1,V2,... with a NAME orientd knows "
                          f"({' '.join(names)})", file=sys.stderr)
                    return 2
                grid[k] = vals
        else:
            grid = {k: v for k, v in LOO_GRID.items() if k in names}
            dropped = [k for k in LOO_GRID if k not in names]
            if dropped:
                print(f"bench_families: leave-one-out grid: orientd has no setting {', '.join(dropped)}; "
                      f"left out (give --grid NAME=V1,V2 for others)")
            if not grid:
                print(f"bench_families: none of the default grid's settings exist in this orientd; give --grid "
                      f"NAME=V1,V2,... (names: {' '.join(names)})", file=sys.stderr)
                return 2

    cache = Path(args.cache)
    trials = list_trials(fams, cache, args.seeds, args.quick)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        t0 = time.perf_counter()
        info = list(pool.map(_job_prepare, trials, itertools.repeat(cache)))
        t_prep = time.perf_counter() - t0
        t0 = time.perf_counter()
        peers: List[Dict[str, List[float]]] = []
        if args.peers or args.offline:
            peers = list(pool.map(_job_peers, trials, info, itertools.repeat(cache), itertools.repeat(args.offline)))
            if not args.peers:
                peers = [{"VQF offline": p["VQF offline"]} for p in peers]
        t_peers = time.perf_counter() - t0

        base = tuple(args.set)
        configs: List[Tuple[str, ...]] = [base]
        if args.leave_one_out:
            if args.grid_mode == "axes":
                configs += [base + (f"{k}={v}",) for k, vals in grid.items() for v in vals]
            else:
                keys = list(grid)
                configs += [base + tuple(f"{k}={v}" for k, v in zip(keys, combo))
                            for combo in itertools.product(*(grid[k] for k in keys))]
        t0 = time.perf_counter()
        jobs = [(c, i) for c in configs for i in range(len(trials))]
        try:
            res = list(pool.map(_job_orient, itertools.repeat(orientd), [trials[i] for _, i in jobs],
                                [info[i] for _, i in jobs], [c for c, _ in jobs], itertools.repeat(False)))
            offline_rows = None
            if args.offline:
                offline_rows = list(pool.map(_job_orient, itertools.repeat(orientd), trials, info,
                                             itertools.repeat(base), itertools.repeat(True)))
        except RuntimeError as e:
            print(f"bench_families: {e}", file=sys.stderr)
            return 1
        t_orient = time.perf_counter() - t0
    by_cfg = {c: res[k * len(trials):(k + 1) * len(trials)] for k, c in enumerate(configs)}
    orient = by_cfg[base]

    print("Accuracy per sensor family, one parameter set (issue 10 benchmark 1). RMS errors in degrees, scored as "
          "../shared/datasets/README.md says (orient.evaluate); means over the family's trials.")
    print(f"Orient: {orientd_src} --replay TRACE --mode 9d|6d" + "".join(f" --set {s}" for s in base)
          + ("   (peers: VQF " + _peer_versions().replace(",", ", ") + "; VQF defaults, Fusion and Madgwick as in "
             "bench_broad.py)" if args.peers else "   (no peers)"))
    summary = [print_family(f, trials, orient, peers if args.peers or args.offline else [], args.trials,
                            offline_rows) for f in fams]

    if args.peers:
        print("\nSummary (target: Orient / VQF <= 0.85 in 9D total on every family, in 6D inclination on inria and "
              "sim; no trial above 1.5x)")
        print(f"  {'family':<8}{'trials':>7}{'Orient 9D':>11}{'VQF 9D':>9}{'ratio':>8}{'Orient 6D':>11}{'VQF 6D':>9}"
              f"{'ratio':>8}{'worst 9D':>10}")
        for s in summary:
            print(f"  {s['family']:<8}{s['n']:>7}{s['orient9']:>11.3f}{s['vqf9']:>9.3f}{s['r9']:>8.3f}"
                  f"{s['orient6']:>11.3f}{s['vqf6']:>9.3f}{s['r6']:>8.3f}{s['worst']:>9.2f}x")
    if args.offline:
        print("\nOffline (issue 13 target: Orient offline / VQF offline <= 0.85 in 9D total and 6D inclination on "
              "every family)")
        print(f"  {'family':<8}{'online 9D':>11}{'offline 9D':>12}{'VQF off 9D':>12}{'ratio':>8}{'online 6D':>11}"
              f"{'offline 6D':>12}{'VQF off 6D':>12}{'ratio':>8}")
        for s in summary:
            print(f"  {s['family']:<8}{s['orient9']:>11.3f}{s['off9']:>12.3f}{s['voff9']:>12.3f}{s['rf9']:>8.3f}"
                  f"{s['orient6']:>11.3f}{s['off6']:>12.3f}{s['voff6']:>12.3f}{s['rf6']:>8.3f}")

    if args.leave_one_out:
        print_loo(trials, by_cfg, base, fams, peers if args.peers else [])

    n_samples = sum(i["n"] for i in info)
    n_runs = 2 * len(configs) * len(trials) + (2 * len(trials) if args.offline else 0)
    print(f"\nruntime {time.perf_counter() - t_start:.1f} s with --jobs {args.jobs}: traces and truth "
          f"{t_prep:.1f} s, peers {t_peers:.1f} s (cached in {cache}), Orient {t_orient:.1f} s for {n_runs} replays "
          f"({len(trials)} trials, {n_samples} samples, {len(configs)} configuration(s))")
    return 0


def print_loo(trials: List[Trial], by_cfg: Dict[Tuple[str, ...], List[dict]], base: Tuple[str, ...],
              fams: Sequence[str], peers: List[Dict[str, List[float]]]) -> None:
    """Leave one family out: choose on the other two, score the held-out one, against the defaults."""
    def fam_means(rows: List[dict], fam: str) -> np.ndarray:
        return np.mean([rows[i]["s"] for i in fam_index(trials, fam)], axis=0)[[0, 3]]  # 9D total, 6D incl

    rel = {c: {f: fam_means(rows, f) / fam_means(by_cfg[base], f) for f in fams} for c, rows in by_cfg.items()}

    def label(c: Tuple[str, ...]) -> str:
        extra = c[len(base):]
        return " ".join(extra) if extra else "defaults"

    print("\nLeave one family out (issue 10 benchmark 2): candidates = the defaults" +
          (" + " + " ".join(base) if base else "") + " and each grid value; score = mean of 9D total and 6D "
          "inclination, each relative to the defaults' on that family (1.000 = the defaults)")
    w = max(len(label(c)) for c in by_cfg) + 2
    print(f"  {'candidate':<{w}}" + "".join(f"{f + ' 9D':>11}{f + ' 6D':>11}" for f in fams))
    for c in by_cfg:
        print(f"  {label(c):<{w}}" + "".join(f"{rel[c][f][0]:>11.3f}{rel[c][f][1]:>11.3f}" for f in fams))
    print(f"\n  {'held out':<9}{'chosen on the other two':<{max(w, 26)}}{'held-out 9D chosen/default':>28}"
          f"{'6D chosen/default':>19}   held-out means (deg) chosen vs defaults")
    for out in fams:
        train = [f for f in fams if f != out]
        best = min(by_cfg, key=lambda c: (np.mean([rel[c][f] for f in train]), c != base))
        d, b = fam_means(by_cfg[base], out), fam_means(by_cfg[best], out)
        extra = ""
        if peers:
            v = np.mean([peers[i]["VQF"] for i in fam_index(trials, out)], axis=0)[[0, 3]]
            extra = f"; / VQF: 9D {b[0] / v[0]:.3f} (defaults {d[0] / v[0]:.3f}), 6D {b[1] / v[1]:.3f} " \
                    f"(defaults {d[1] / v[1]:.3f})"
        print(f"  {out:<9}{label(best):<{max(w, 26)}}{b[0] / d[0]:>28.3f}{b[1] / d[1]:>19.3f}   9D {b[0]:.3f} vs "
              f"{d[0]:.3f}, 6D {b[1]:.3f} vs {d[1]:.3f}{extra}")
    print("  (a choice above 1.000 on its held-out family helped the two it was chosen on at that family's cost: "
          "not a default)")


if __name__ == "__main__":
    sys.exit(main())
