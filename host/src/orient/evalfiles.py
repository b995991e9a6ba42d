# SPDX-License-Identifier: MIT
"""Orientation estimate files and their evaluation against a trace's truth (``orient eval``). (Not named
``orient.estimate``: that is the API function that runs the estimator.)

An *estimate file* is CSV with a header row holding at least ``t,qw,qx,qy,qz`` (scalar first, body->world ENU),
columns found by name, ``#`` lines before the header ignored, empty fields = no estimate at that row. Both the
``orient log`` CSV and ``orientd --replay`` output (CONVENTIONS.md, "Replay contract") are estimate files; a trace
with truth is one too (used by ``orient plot``).

Matching by time (``match_times``): each trace sample is paired with the estimate row nearest in time, if it is
within ``tol`` (default: half the trace's median sample step); trace samples with no estimate that close are not
scored. No interpolation: an estimate at a lower rate than the trace is scored at the samples it has.
``orientd --replay`` writes one row per trace sample with the trace's own ``t``, so every sample matches exactly.
A device log has the device clock; when its time range does not overlap the trace's at all, the estimate is
shifted so that its first row lines up with the trace's first sample (``align='auto'``; ``'start'`` always does
this, ``'none'`` never), and the report says so.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from orient.trace import Log, TraceError, read_log

QCOLS = ("qw", "qx", "qy", "qz")

# The one reader of the CSV dialect is orient.trace.read_log (orient.csvio does the parsing); these names stay for
# the callers that knew them.
EstimateError = TraceError
Estimate = Log


def read_estimate(path: str, columns: Optional[Sequence[str]] = None,
                  progress: Optional[Callable[[int, Optional[int]], None]] = None) -> Log:
    """An estimate file: :func:`orient.trace.read_log` (``t``, ``q``/``quat``, ``columns``)."""
    return read_log(path, columns=columns, progress=progress)


def match_times(est_t: np.ndarray, trace_t: np.ndarray, tol: Optional[float] = None,
                block: int = 1 << 18) -> np.ndarray:
    """For each trace time the index of the nearest estimate time within ``tol``, or -1 (in blocks of trace
    times, so the temporaries stay small for a long trace)."""
    if tol is None:
        tol = 0.5 * float(np.median(np.diff(trace_t))) if len(trace_t) > 1 else 1e-6
    out = np.full(len(trace_t), -1, dtype=np.int64)
    if len(est_t) == 0:
        return out
    for k in range(0, len(trace_t), block):
        tt = trace_t[k:k + block]
        j = np.clip(np.searchsorted(est_t, tt), 1, max(len(est_t) - 1, 1))
        j0 = j - 1
        if len(est_t) == 1:
            best = np.zeros(len(tt), dtype=np.int64)
        else:
            best = np.where(np.abs(est_t[j0] - tt) <= np.abs(est_t[j] - tt), j0, j)
        ok = np.abs(est_t[best] - tt) <= tol
        out[k:k + block][ok] = best[ok]
    return out


@dataclass
class EvalResult:
    scores: object            # orient.evaluate.Scores
    errors: object            # orient.evaluate.Errors over the trace samples (NaN where unmatched)
    t: np.ndarray             # trace time
    matched: int
    offset: float
    aligned: bool


def evaluate_files(estimate_path: str, trace_path: str, align: str = "auto", tol: Optional[float] = None,
                   offset: float = 0.0, quiet: bool = True) -> EvalResult:
    """Score an estimate file against a trace's truth. Memory: the estimate's t and quaternion, the trace's t, truth
    and moving flags, and the three per-sample errors -- about 100 bytes per sample (1 h at 1 kHz: about 0.5 GB);
    the other columns of both files are checked as they are read, not kept."""
    from orient import evaluate
    from orient.progress import file_bar
    from orient.trace import read_trace_table

    with file_bar(estimate_path, "reading estimate", quiet=quiet) as bar:
        est = read_log(estimate_path, columns=(), progress=bar.update_to)
    have = np.isfinite(est.quat).all(axis=1)
    if not have.any():
        raise EstimateError(f"{estimate_path}: no row holds a quaternion")
    if have.all():
        et, eq = est.t, est.quat
    else:
        et, eq = est.t[have], est.quat[have]
    del est, have
    with file_bar(trace_path, "reading trace", quiet=quiet) as bar:
        tr = read_trace_table(trace_path, keep=("t",) + QCOLS + ("moving",), progress=bar.update_to)
    c = tr.columns
    if "quat" not in tr.groups:
        raise EstimateError(f"{trace_path}: the trace has no truth (qw,qx,qy,qz) to evaluate against")
    if "not ground truth" in getattr(tr, "meta", {}).get("quaternion", ""):  # an orient log (issue 12)
        raise EstimateError(f"{trace_path}: its qw,qx,qy,qz are a device's own estimate (its metadata says so: "
                            f"'quaternion: {tr.meta['quaternion']}'), not ground truth to evaluate against")
    tt, q_truth = c["t"], tr.groups["quat"]
    n = len(tt)
    moving = (c["moving"] == 1.0) if "moving" in c else None
    del c, tr
    if offset:
        et = et + offset
    aligned = False
    if n and (align == "start" or (align == "auto" and (et[-1] < tt[0] or et[0] > tt[-1]))):
        shift = tt[0] - et[0]
        et = et + shift
        offset += shift
        aligned = True
    idx = match_times(et, tt, tol)
    q_est = np.full((n, 4), np.nan)
    matched = 0
    for k in range(0, n, 1 << 18):  # in blocks: no (N, 4) temporary
        sel = idx[k:k + (1 << 18)]
        ok = sel >= 0
        q_est[k:k + (1 << 18)][ok] = eq[sel[ok]]
        matched += int(ok.sum())
    if not matched and n:  # issue 12: say so, rather than "truth is missing"
        raise EstimateError(f"{estimate_path} and {trace_path} do not overlap in time: estimate t {et[0]:.6f} .. "
                            f"{et[-1]:.6f} s{f' (after an offset of {offset:+.6f} s)' if offset else ''}, trace t "
                            f"{tt[0]:.6f} .. {tt[-1]:.6f} s, no row within the match tolerance; --align start or "
                            f"--offset S lines them up")
    del idx, ok, eq, et
    err = evaluate.errors(q_est, q_truth)
    mask = np.isfinite(q_truth).all(axis=1) & np.isfinite(q_est).all(axis=1)
    del q_est, q_truth
    if moving is not None:
        mask &= moving
    scores = evaluate.score_errors(err, mask)
    return EvalResult(scores, err, tt, matched, offset, aligned)


def report_text(r: EvalResult, estimate_path: str, trace_path: str) -> str:
    s = r.scores
    how = (f"estimate shifted by {r.offset:+.6f} s to line up its first row with the trace's first sample"
           if r.aligned else (f"estimate time offset {r.offset:+.6f} s" if r.offset else "times as written"))
    return "\n".join([
        f"estimate {estimate_path} against truth in {trace_path}",
        f"matched {r.matched} of {len(r.t)} trace samples by nearest time ({how})",
        f"scored {s.samples} samples (moving where marked, truth present)",
        f"total RMSE        {s.total_deg:9.4f} deg",
        f"heading RMSE      {s.heading_deg:9.4f} deg",
        f"inclination RMSE  {s.inclination_deg:9.4f} deg",
    ])


def run_eval(estimate_path: str, trace_path: str, out_png: Optional[str] = None, align: str = "auto",
             tol: Optional[float] = None, offset: float = 0.0, quiet: bool = False) -> int:
    """``orient eval``: the report on stdout, progress bars on stderr (a terminal only, and not with quiet)."""
    try:
        r = evaluate_files(estimate_path, trace_path, align, tol, offset, quiet=quiet)
    except (EstimateError, TraceError, ValueError) as e:
        print(f"orient eval: {e}", file=sys.stderr)
        return 1
    print(report_text(r, estimate_path, trace_path))
    if out_png:
        from orient.plot import plot_errors

        try:
            plot_errors(r, out_png, title=f"{os.path.basename(estimate_path)} vs {os.path.basename(trace_path)}")
        except (OSError, ValueError) as e:
            print(f"orient eval: cannot write {out_png}: {e}", file=sys.stderr)
            return 1
        print(f"report plot: {out_png}", file=sys.stderr)
    return 0
