# SPDX-License-Identifier: MIT
"""The one Python reader and writer of Orient trace files (../shared/CONVENTIONS.md, "Trace files").

A trace is UTF-8 CSV: ``# key: value`` metadata lines first, one header row, one row per sample. Columns are found
by name in any order; ``t, gx, gy, gz, ax, ay, az`` are required, ``mx, my, mz`` (µT), truth ``qw, qx, qy, qz``
(scalar first, body->world ENU) and ``moving`` (1 where a benchmark scores the sample) are optional, and unknown
columns are ignored. An empty field or ``nan`` means "not measured at this sample".

Decisions where the convention leaves a choice (the C reader, firmware/app/trace.c, follows the same file format):
- A header with no rows is a valid trace of zero samples; an empty file (or one with only metadata) is an error.
- ``t`` must be finite and strictly increasing. ``inf`` in any field is an error (it is never "not measured").
- A vector group (gyro, accelerometer, magnetometer, truth quaternion) is measured or not as a whole: a row that
  fills some of its fields and leaves others empty is an error.
- A measured truth quaternion must have unit norm (within 1e-3) -- anything else is not a rotation.
- ``moving`` is 0 or 1; an empty field counts as 0 (not scored).
- ``#`` lines before the header without a ``key: value`` pair are comments; a ``#`` line after the header is an error.
- Blank lines are allowed only at the end of the file. CRLF line endings are accepted.

Every error is a :class:`TraceError` (a ``ValueError``) whose message names the file, the line and the problem,
e.g. ``trace.csv:17: column 'gx': 'abc' is not a number``.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import IO, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

from orient.csvio import Chunk, CsvError, Table, read_table

__all__ = ["Trace", "TraceError", "read_trace", "write_trace", "Log", "read_log", "read_trace_table",
           "REQUIRED_COLUMNS", "OPTIONAL_COLUMNS"]

REQUIRED_COLUMNS = ("t", "gx", "gy", "gz", "ax", "ay", "az")
MAG_COLUMNS = ("mx", "my", "mz")
QUAT_COLUMNS = ("qw", "qx", "qy", "qz")
OPTIONAL_COLUMNS = MAG_COLUMNS + QUAT_COLUMNS + ("moving",)
_GROUPS = (("gyro", ("gx", "gy", "gz")), ("accelerometer", ("ax", "ay", "az")), ("magnetometer", MAG_COLUMNS),
           ("truth quaternion", QUAT_COLUMNS))
_QUAT_NORM_TOL = 1e-3

PathOrFile = Union[str, "os.PathLike[str]", IO[str], IO[bytes]]


class TraceError(CsvError):
    """A malformed trace or log file (a ``ValueError``); the message names the file, the line (where there is one)
    and the problem."""


@dataclass
class Trace:
    """One recorded or simulated IMU trace, in SI units (s, rad/s, m/s², µT).

    ``gyr``, ``acc`` and ``mag`` are (N, 3) with NaN rows where the sensor gave no sample (``mag`` is None when the
    trace has no magnetometer at all); ``quat`` is the (N, 4) truth, scalar first, body->world ENU, NaN rows where
    the reference lost track, or None; ``moving`` is an (N,) bool array or None; ``meta`` holds the ``#`` metadata
    (``source``, ``rate_hz``, ``frame`` and any other keys) as strings.
    """

    t: np.ndarray
    gyr: np.ndarray
    acc: np.ndarray
    mag: Optional[np.ndarray] = None
    quat: Optional[np.ndarray] = None
    moving: Optional[np.ndarray] = None
    meta: Dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float).reshape(-1)
        n = self.t.shape[0]

        def arr(name: str, value, width: int) -> np.ndarray:
            a = np.asarray(value, dtype=float)
            if a.shape != (n, width):
                raise ValueError(f"Trace.{name} must have shape ({n}, {width}) to match t, got {a.shape}")
            return a

        self.gyr = arr("gyr", self.gyr, 3)
        self.acc = arr("acc", self.acc, 3)
        if self.mag is not None:
            self.mag = arr("mag", self.mag, 3)
        if self.quat is not None:
            self.quat = arr("quat", self.quat, 4)
        if self.moving is not None:
            m = np.asarray(self.moving)
            if m.shape != (n,):
                raise ValueError(f"Trace.moving must have shape ({n},) to match t, got {m.shape}")
            self.moving = m.astype(bool)
        self.meta = {str(k): str(v) for k, v in dict(self.meta).items()}

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def rate_hz(self) -> float:
        """Nominal rate: the ``rate_hz`` metadata if given, else 1 / the median time step (NaN below 2 samples)."""
        if "rate_hz" in self.meta:
            try:
                return float(self.meta["rate_hz"])
            except ValueError:
                pass
        if len(self) < 2:
            return math.nan
        return float(1.0 / np.median(np.diff(self.t)))

    @property
    def source(self) -> str:
        return self.meta.get("source", "")


def read_trace(path_or_file: PathOrFile, *, progress: Optional[Callable[[int, Optional[int]], None]] = None
               ) -> Trace:
    """Read a trace file (path, or an open text/binary file). Raises :class:`TraceError` on a malformed trace.

    ``progress(bytes_read, bytes_total)`` (total None when unknown) is called as the file is read, e.g. an
    :func:`orient.progress.bar`'s ``update_to``.
    """
    table = read_trace_table(path_or_file, progress=progress)
    c, g = table.columns, table.groups
    moving = (c["moving"] == 1.0) if "moving" in c else None  # NaN (empty) is 0: not scored
    return Trace(t=c["t"], gyr=g["gyr"], acc=g["acc"], mag=g.get("mag"), quat=g.get("quat"), moving=moving,
                 meta=table.meta)


TRACE_GROUPS = {"gyr": ("gx", "gy", "gz"), "acc": ("ax", "ay", "az"), "mag": MAG_COLUMNS, "quat": QUAT_COLUMNS}


def read_trace_table(path_or_file: PathOrFile, *, keep: Optional[Sequence[str]] = None,
                     progress: Optional[Callable[[int, Optional[int]], None]] = None) -> Table:
    """Read and check a whole trace like :func:`read_trace`, but return only the ``keep`` columns (default all of
    the trace's columns) as (N,) arrays in an :class:`orient.csvio.Table` -- for a caller that needs a few columns
    of a long trace (``orient eval`` needs t, the truth and moving, not the samples)."""
    checker = _TraceChecks()
    try:
        return read_table(path_or_file, header_check=_trace_header, what="trace", groups=TRACE_GROUPS,
                          want=lambda header: [c for c in REQUIRED_COLUMNS + OPTIONAL_COLUMNS if c in header],
                          strict=REQUIRED_COLUMNS + OPTIONAL_COLUMNS, check=checker, keep=keep, progress=progress)
    except CsvError as e:
        if isinstance(e, TraceError):
            raise
        raise TraceError(str(e)) from None


def _trace_header(table: Table) -> None:
    name, line, cols = table.name, table.header_line, set(table.header)
    missing = [c for c in REQUIRED_COLUMNS if c not in cols]
    if missing:
        raise TraceError(f"{name}:{line}: header lacks required column(s) {', '.join(missing)}"
                         f" (header: {','.join(table.header)!r})")
    for group in (MAG_COLUMNS, QUAT_COLUMNS):
        have = [c for c in group if c in cols]
        if have and len(have) != len(group):
            raise TraceError(f"{name}:{line}: header has {', '.join(have)} but not "
                             f"{', '.join(c for c in group if c not in cols)}")
    meta = table.meta
    first: Dict[str, tuple] = {}
    for ln, key, value in table.meta_lines:
        if key == "rate_hz" and key in first and value != first[key][1]:
            raise TraceError(f"{name}:{ln}: metadata 'rate_hz' given twice with different values "
                             f"({first[key][1]!r} on line {first[key][0]}, {value!r} here)")
        first.setdefault(key, (ln, value))
    last = {key: ln for ln, key, _ in table.meta_lines}
    if "rate_hz" in meta:
        try:
            rate = float(meta["rate_hz"].split()[0])
        except (ValueError, IndexError):
            rate = math.nan
        if not (math.isfinite(rate) and rate > 0):
            raise TraceError(f"{name}:{last['rate_hz']}: metadata 'rate_hz: {meta['rate_hz']}' is not a "
                             "positive number")
        meta["rate_hz"] = meta["rate_hz"].split()[0]
    if "frame" in meta and meta["frame"].split()[:1] != ["ENU"]:
        # As the C reader (firmware/app/trace.c): traces are ENU (CONVENTIONS.md); another frame is not converted.
        raise TraceError(f"{name}:{last['frame']}: metadata frame: '{meta['frame']}' is not supported "
                         "(traces are ENU, CONVENTIONS.md)")


def _first_not_increasing(t: np.ndarray, prev_t: float) -> Optional[tuple]:
    """(row, previous t) of the first row of a block whose t does not exceed the one before it (the block's first row
    against ``prev_t``, the last t of the block before; NaN compares False), or None."""
    prev = np.empty(len(t))
    prev[0] = prev_t
    prev[1:] = t[:-1]
    back = np.flatnonzero(t <= prev)
    return (int(back[0]), float(prev[back[0]])) if back.size else None


def _first_partly_empty(cols: Sequence[np.ndarray]) -> Optional[int]:
    """The first row where some but not all of the columns are NaN, or None."""
    nan = [np.isnan(c) for c in cols]
    partial = np.flatnonzero(np.logical_or.reduce(nan) & ~np.logical_and.reduce(nan))
    return int(partial[0]) if partial.size else None


class _TraceChecks:
    """The row checks of a trace, block by block (the earliest bad row of a block is reported; blocks come in
    order, so that is the earliest of the file)."""

    def __init__(self) -> None:
        self.prev_t = math.nan

    def __call__(self, ch: Chunk) -> None:
        v = ch.values
        n = len(ch)
        if n == 0:
            return
        problems: List[tuple] = []
        for c, a in (v.items() if ch.maybe_inf else ()):
            bad = np.flatnonzero(np.isinf(a))
            if bad.size:
                problems.append((int(bad[0]), 0, f"column '{c}': infinite value '{ch.raw(int(bad[0]), ch.col(c))}'"))
        t = v["t"]
        bad_t = np.flatnonzero(np.isnan(t))
        if bad_t.size:
            problems.append((int(bad_t[0]), 1, "column 't' is empty or nan: every sample needs a time"))
        back = _first_not_increasing(t, self.prev_t)  # NaN compares False: the missing-time problem above
        if back:
            r, before = back
            problems.append((r, 2, f"t = {float(t[r])!r} does not increase (previous row t = {before!r})"))
        for label, group in _GROUPS:
            if group[0] not in v:
                continue
            r = _first_partly_empty([v[c] for c in group])
            if r is not None:
                empty = [c for c in group if math.isnan(v[c][r])]
                problems.append((r, 3, f"{label} partly measured: {', '.join(empty)} empty or nan but not "
                                       f"{', '.join(c for c in group if c not in empty)}"))
        if "qw" in v:
            norm = np.sqrt(v["qw"] ** 2 + v["qx"] ** 2 + v["qy"] ** 2 + v["qz"] ** 2)
            bad = np.flatnonzero(np.abs(norm - 1.0) > _QUAT_NORM_TOL)  # NaN rows compare False: not measured
            if bad.size:
                r = int(bad[0])
                problems.append((r, 4, f"truth quaternion has norm {norm[r]:.6g}, not 1"))
        if "moving" in v:
            mv = v["moving"]
            bad = np.flatnonzero(~np.isnan(mv) & (mv != 0.0) & (mv != 1.0))
            if bad.size:
                r = int(bad[0])
                problems.append((r, 5, f"column 'moving': '{ch.raw(r, ch.col('moving'))}' is not 0 or 1"))
        if problems:
            r, _, msg = min(problems, key=lambda p: (p[0], p[1]))
            raise TraceError(f"{ch.name}:{ch.first_line + r}: {msg}")
        self.prev_t = float(t[-1])


@dataclass
class Log:
    """An ``orient log`` file, ``orientd --replay`` output or any file of the dialect with ``t,qw,qx,qy,qz``.

    ``t`` (N,) and ``quat`` (N, 4, scalar first, body->world ENU; NaN rows where the file has no estimate) always;
    ``columns`` every numeric column by name as (N,) arrays (``qw`` ... are views of ``quat``), NaN where empty;
    the groups a log may have as (N, k) arrays, None where the file lacks them: ``rpy`` (roll, pitch, yaw, rad),
    ``bias`` (bias_gx.. or bx,by,bz, rad/s), ``std`` (std_incl, std_heading or incl_std, heading_std, rad),
    ``gyr``, ``acc``, ``mag`` (the samples of a log with SAMPLE frames); ``flags`` and ``mode`` (N,) or None.
    ``meta`` holds the ``#`` metadata; ``path`` the file's name.
    """

    t: np.ndarray
    quat: np.ndarray
    columns: Dict[str, np.ndarray]
    meta: Dict[str, str] = field(default_factory=dict)
    path: str = ""
    first_line: int = 0

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def q(self) -> np.ndarray:
        """The same as ``quat``."""
        return self.quat

    def group(self, *alternatives: Sequence[str]) -> Optional[np.ndarray]:
        """The first of the column groups the file has in full, as an (N, k) array; None if none."""
        for names in alternatives:
            if all(c in self.columns for c in names):
                return np.stack([self.columns[c] for c in names], axis=1)
        return None

    @property
    def rpy(self) -> Optional[np.ndarray]:
        return self.group(("roll", "pitch", "yaw"))

    @property
    def bias(self) -> Optional[np.ndarray]:
        return self.group(("bias_gx", "bias_gy", "bias_gz"), ("bx", "by", "bz"))

    @property
    def std(self) -> Optional[np.ndarray]:
        return self.group(("std_incl", "std_heading"), ("incl_std", "heading_std"))

    @property
    def gyr(self) -> Optional[np.ndarray]:
        return self.group(("gx", "gy", "gz"))

    @property
    def acc(self) -> Optional[np.ndarray]:
        return self.group(("ax", "ay", "az"))

    @property
    def mag(self) -> Optional[np.ndarray]:
        return self.group(MAG_COLUMNS)

    @property
    def flags(self) -> Optional[np.ndarray]:
        return self.columns.get("flags")

    @property
    def mode(self) -> Optional[np.ndarray]:
        return self.columns.get("mode")


LOG_REQUIRED = ("t",) + QUAT_COLUMNS


def read_log(path_or_file: PathOrFile, *, columns: Optional[Sequence[str]] = None,
             progress: Optional[Callable[[int, Optional[int]], None]] = None) -> Log:
    """Read a log or estimate file: ``orient log`` output, ``orientd --replay`` output, a trace with truth.

    Columns are found by name; ``t,qw,qx,qy,qz`` are required and must be numbers (``t`` finite and increasing, a
    quaternion given whole or not at all); any other column that holds text is left out. ``columns`` limits what is
    kept (``t`` and the quaternion always are), to save memory on long logs. Raises :class:`TraceError` naming the
    file and line.
    """
    checker = _LogChecks()
    keep = None if columns is None else list(dict.fromkeys(LOG_REQUIRED + tuple(columns)))

    def want(header: List[str]) -> List[str]:
        named = [h for h in header if h]
        return named if keep is None else [c for c in named if c in keep]

    try:
        table = read_table(path_or_file, header_check=_log_header, want=want, strict=LOG_REQUIRED, check=checker,
                           what="log", progress=progress, groups={"quat": QUAT_COLUMNS})
    except CsvError as e:
        if isinstance(e, TraceError):
            raise
        raise TraceError(str(e)) from None
    c = table.columns
    return Log(t=c["t"], quat=table.groups["quat"], columns=c, meta=table.meta, path=table.name,
               first_line=table.first_line)


def _log_header(table: Table) -> None:
    missing = [c for c in LOG_REQUIRED if c not in table.header]
    if missing:
        raise TraceError(f"{table.name}:{table.header_line}: header lacks column(s) {', '.join(missing)}"
                         f" (a log needs {','.join(LOG_REQUIRED)})")


class _LogChecks:
    def __init__(self) -> None:
        self.prev_t = math.nan

    def __call__(self, ch: Chunk) -> None:
        v = ch.values
        n = len(ch)
        if n == 0:
            return
        t = v["t"]
        problems: List[tuple] = []
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            problems.append((int(bad[0]), "column 't' is empty or not finite"))
        back = _first_not_increasing(t, self.prev_t)
        if back:
            r, before = back
            problems.append((r, f"t does not increase ({before:.9g} then {t[r]:.9g})"))
        partial = _first_partly_empty([v[c] for c in QUAT_COLUMNS])
        if partial is not None:
            problems.append((partial, "quaternion partly empty"))
        if problems:
            r, msg = min(problems, key=lambda p: p[0])
            raise TraceError(f"{ch.name}:{ch.first_line + r}: {msg}")
        self.prev_t = float(t[-1])


WRITE_BLOCK = 1 << 15
"""Rows formatted at a time by :func:`write_trace` (its memory need beyond the trace is a few blocks of text)."""


def write_trace(path: Union[str, "os.PathLike[str]", IO[str]], trace: Trace, *, exact: bool = False,
                source: Optional[str] = None, progress: Optional[Callable[[int, Optional[int]], None]] = None
                ) -> None:
    """Write ``trace`` as a trace file (path, ``-`` is not special; or an open text file).

    Metadata: ``source`` (argument, else ``trace.meta['source']``), ``rate_hz`` (meta, else the median step),
    ``frame: ENU``, then the other meta keys. ``t`` is written round-trip exact (shortest repr) so time steps are
    exact; the other fields with 9 significant digits (float32-exact, sub-µ relative), or round-trip exact with
    ``exact=True``. NaN is written as an empty field. Infinite values are refused with a ValueError.
    ``progress(rows_written, rows_total)`` is called after each block of rows.
    """
    n = len(trace)
    blocks = [("t", trace.t[:, None], ("t",)), ("gyr", trace.gyr, ("gx", "gy", "gz")),
              ("acc", trace.acc, ("ax", "ay", "az"))]
    if trace.mag is not None:
        blocks.append(("mag", trace.mag, MAG_COLUMNS))
    if trace.quat is not None:
        blocks.append(("quat", trace.quat, QUAT_COLUMNS))
    for label, a, _ in blocks:
        if np.isinf(a).any():
            r = int(np.nonzero(np.isinf(a).any(axis=a.ndim - 1))[0][0])
            raise ValueError(f"write_trace: trace.{label} row {r} is infinite; a trace holds finite values or NaN")
        nan = np.isnan(a)
        part = np.nonzero(nan.any(axis=1) & ~nan.all(axis=1))[0]
        if label != "t" and part.size:
            raise ValueError(f"write_trace: trace.{label} row {int(part[0])} is partly NaN; a sensor's axes are "
                             "measured (or not) together")
    if n and not np.isfinite(trace.t).all():
        raise ValueError("write_trace: trace.t must be finite")
    if n > 1 and not (np.diff(trace.t) > 0).all():
        r = int(np.nonzero(~(np.diff(trace.t) > 0))[0][0]) + 1
        raise ValueError(f"write_trace: trace.t does not increase at row {r}")
    meta = dict(trace.meta)
    src = source if source is not None else meta.pop("source", "")
    meta.pop("source", None)
    rate = meta.pop("rate_hz", None)
    if rate is None:
        rate = f"{trace.rate_hz:.9g}" if n > 1 else ""
    meta.pop("frame", None)
    head = [f"# source: {_one_line(src)}"]
    if rate != "":
        head.append(f"# rate_hz: {rate}")
    head.append("# frame: ENU")
    for k, v in meta.items():
        head.append(f"# {_one_line(k)}: {_one_line(v)}")
    names: List[str] = []
    fmts: List[str] = []
    arrays: List[np.ndarray] = []
    for label, a, cols in blocks:
        names.extend(cols)
        fmts.extend(["%r" if (label == "t" or exact) else "%.9g"] * len(cols))
        arrays.append(a)
    if trace.moving is not None:
        names.append("moving")
        fmts.append("%d")
        arrays.append(trace.moving[:, None])
    row_fmt = ",".join(fmts)
    own = isinstance(path, (str, os.PathLike))
    f = open(path, "w", encoding="utf-8", newline="\n") if own else path
    try:
        f.write("\n".join(head + [",".join(names)]) + "\n")
        for k in range(0, n, WRITE_BLOCK):
            # One % per block of rows (not per row); only numbers reach here, so the only letters in the text are
            # exponents and 'nan' (inf was refused): NaN becomes an empty field.
            vals = np.concatenate([np.asarray(a[k:k + WRITE_BLOCK], dtype=float) for a in arrays], axis=1)
            m = vals.shape[0]
            text = ("\n".join([row_fmt] * m) % tuple(vals.ravel().tolist())).replace("nan", "")
            f.write(text + "\n")
            if progress is not None:
                progress(k + m, n)
    finally:
        if own:
            f.close()


def _one_line(s: str) -> str:
    return " ".join(str(s).splitlines())
