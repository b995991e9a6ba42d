# SPDX-License-Identifier: MIT
"""Orientation estimate files and their evaluation against a trace's truth (``orient eval``).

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

import math
import os
import sys
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

QCOLS = ("qw", "qx", "qy", "qz")


class EstimateError(ValueError):
    """A malformed estimate file; the message names the file, the line and the problem."""


@dataclass
class Estimate:
    t: np.ndarray                 # (N,) s
    q: np.ndarray                 # (N, 4), NaN rows where the file has no estimate
    columns: Dict[str, np.ndarray]  # every numeric column by name (NaN where empty)
    path: str = ""


def read_estimate(path: str) -> Estimate:
    name = os.fspath(path)
    try:
        with open(name, "r", encoding="utf-8-sig", newline="") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise EstimateError(f"{name}: cannot read: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise EstimateError(f"{name}: not UTF-8 text ({e.reason})") from None
    i = 0
    while i < len(lines) and (lines[i].startswith("#") or not lines[i].strip()):
        i += 1
    if i == len(lines):
        raise EstimateError(f"{name}: no header row (expected one starting t,qw,qx,qy,qz)")
    header = [h.strip().strip('"') for h in lines[i].split(",")]
    missing = [c for c in ("t",) + QCOLS if c not in header]
    if missing:
        raise EstimateError(f"{name}:{i + 1}: header lacks column(s) {', '.join(missing)}")
    data = lines[i + 1:]
    while data and not data[-1].strip():
        data.pop()  # blank lines at the end are allowed
    cols = _fast_columns(data, header)
    if cols is None:
        cols = _slow_columns(data, header, name, i + 2)
    nrows = len(data)
    t = cols["t"]
    if not np.isfinite(t).all():
        k = int(np.flatnonzero(~np.isfinite(t))[0])
        raise EstimateError(f"{name}:{i + 2 + k}: column 't' is empty or not finite")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        raise EstimateError(f"{name}:{i + 3 + int(bad[0])}: t does not increase ({t[bad[0]]:.9g} then "
                            f"{t[bad[0] + 1]:.9g})")
    q = np.stack([cols[c] for c in QCOLS], axis=1) if nrows else np.zeros((0, 4))
    partial = np.isnan(q).any(axis=1) & ~np.isnan(q).all(axis=1)
    if partial.any():
        k = int(np.flatnonzero(partial)[0])
        raise EstimateError(f"{name}:{i + 2 + k}: quaternion partly empty")
    return Estimate(t, q, cols, name)


def _fast_columns(data, header) -> Optional[Dict[str, np.ndarray]]:
    """All columns with numpy's string-to-float conversion; None when anything is irregular (the slow path then
    finds and names the problem)."""
    ncol = len(header)
    try:
        fields = [line.split(",") for line in data]
        if any(len(f) != ncol for f in fields):
            return None
        arr = np.array(fields, dtype=str).reshape(len(data), ncol)
        arr = np.char.strip(arr)
        arr = np.where(arr == "", "nan", arr)
        out = {}
        for j, col in enumerate(header):
            try:
                out[col] = arr[:, j].astype(float)
            except ValueError:
                if col in ("t",) + QCOLS:
                    return None
        return out
    except (ValueError, MemoryError):
        return None


def _slow_columns(data, header, name: str, first_line: int) -> Dict[str, np.ndarray]:
    ncol = len(header)
    rows = []
    for k, line in enumerate(data):
        ln = first_line + k
        if not line.strip():
            raise EstimateError(f"{name}:{ln}: blank line before more data")
        parts = line.split(",")
        if len(parts) != ncol:
            raise EstimateError(f"{name}:{ln}: {len(parts)} fields, the header has {ncol}")
        vals = []
        for col, p in zip(header, parts):
            p = p.strip()
            if p == "" or p.lower() == "nan":
                vals.append(math.nan)
                continue
            try:
                vals.append(float(p))
            except ValueError:
                vals.append(None)
                if col in ("t",) + QCOLS:
                    raise EstimateError(f"{name}:{ln}: column {col!r}: {p!r} is not a number") from None
        rows.append(vals)
    cols: Dict[str, np.ndarray] = {}
    for j, col in enumerate(header):
        vals = [r[j] for r in rows]
        if any(v is None for v in vals):
            continue  # a text column (not ours); ignored like unknown trace columns
        cols[col] = np.array(vals, dtype=float)
    return cols


def match_times(est_t: np.ndarray, trace_t: np.ndarray, tol: Optional[float] = None) -> np.ndarray:
    """For each trace time the index of the nearest estimate time within ``tol``, or -1."""
    if tol is None:
        tol = 0.5 * float(np.median(np.diff(trace_t))) if len(trace_t) > 1 else 1e-6
    out = np.full(len(trace_t), -1, dtype=np.int64)
    if len(est_t) == 0:
        return out
    j = np.clip(np.searchsorted(est_t, trace_t), 1, max(len(est_t) - 1, 1))
    j0 = j - 1
    if len(est_t) == 1:
        best = np.zeros(len(trace_t), dtype=np.int64)
    else:
        best = np.where(np.abs(est_t[j0] - trace_t) <= np.abs(est_t[j] - trace_t), j0, j)
    ok = np.abs(est_t[best] - trace_t) <= tol
    out[ok] = best[ok]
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
                   offset: float = 0.0) -> EvalResult:
    from orient import evaluate
    from orient.trace import read_trace

    est = read_estimate(estimate_path)
    tr = read_trace(trace_path)
    if tr.quat is None:
        raise EstimateError(f"{trace_path}: the trace has no truth (qw,qx,qy,qz) to evaluate against")
    have = np.isfinite(est.q).all(axis=1)
    et, eq = est.t[have] + offset, est.q[have]
    if len(et) == 0:
        raise EstimateError(f"{estimate_path}: no row holds a quaternion")
    aligned = False
    if align == "start" or (align == "auto" and (et[-1] < tr.t[0] or et[0] > tr.t[-1])):
        shift = tr.t[0] - et[0]
        et = et + shift
        offset += shift
        aligned = True
    idx = match_times(et, tr.t, tol)
    ok = idx >= 0
    q_est = np.full((len(tr), 4), np.nan)
    q_est[ok] = eq[idx[ok]]
    err = evaluate.errors(np.where(ok[:, None], q_est, 1.0), np.where(np.isfinite(tr.quat), tr.quat, 1.0))
    nan = np.where(ok & np.isfinite(tr.quat).all(axis=1), 0.0, np.nan)
    err = evaluate.Errors(err.total + nan, err.heading + nan, err.inclination + nan)
    scores = evaluate.score(q_est, tr.quat, tr.moving)
    return EvalResult(scores, err, tr.t, int(ok.sum()), offset, aligned)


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
             tol: Optional[float] = None, offset: float = 0.0) -> int:
    from orient.trace import TraceError

    try:
        r = evaluate_files(estimate_path, trace_path, align, tol, offset)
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
