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

import io
import math
import os
from dataclasses import dataclass, field
from typing import IO, Dict, List, Optional, Sequence, Union

import numpy as np

__all__ = ["Trace", "TraceError", "read_trace", "write_trace", "REQUIRED_COLUMNS", "OPTIONAL_COLUMNS"]

REQUIRED_COLUMNS = ("t", "gx", "gy", "gz", "ax", "ay", "az")
MAG_COLUMNS = ("mx", "my", "mz")
QUAT_COLUMNS = ("qw", "qx", "qy", "qz")
OPTIONAL_COLUMNS = MAG_COLUMNS + QUAT_COLUMNS + ("moving",)
_GROUPS = (("gyro", ("gx", "gy", "gz")), ("accelerometer", ("ax", "ay", "az")), ("magnetometer", MAG_COLUMNS),
           ("truth quaternion", QUAT_COLUMNS))
_QUAT_NORM_TOL = 1e-3

PathOrFile = Union[str, "os.PathLike[str]", IO[str], IO[bytes]]


class TraceError(ValueError):
    """A malformed trace file; the message names the file, the line (where there is one) and the problem."""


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


def _name_of(f) -> str:
    name = getattr(f, "name", None)
    return str(name) if isinstance(name, (str, os.PathLike)) else "<stream>"


def read_trace(path_or_file: PathOrFile) -> Trace:
    """Read a trace file (path, or an open text/binary file). Raises :class:`TraceError` on a malformed trace."""
    if isinstance(path_or_file, (str, os.PathLike)):
        name = os.fspath(path_or_file)
        try:
            with open(name, "rb") as f:
                raw = f.read()
        except OSError as e:
            raise TraceError(f"{name}: cannot read: {e.strerror or e}") from None
    else:
        name = _name_of(path_or_file)
        raw = path_or_file.read()
    if isinstance(raw, bytes):
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            line = raw[: e.start].count(b"\n") + 1
            raise TraceError(f"{name}:{line}: not UTF-8 text ({e.reason})") from None
    else:
        text = raw[1:] if raw.startswith("\ufeff") else raw
    return _parse(text, name)


def _parse(text: str, name: str) -> Trace:
    lines = text.splitlines()
    meta: Dict[str, str] = {}
    meta_line: Dict[str, int] = {}
    i = 0
    n_lines = len(lines)
    while i < n_lines and lines[i].lstrip().startswith("#"):
        body = lines[i].lstrip()[1:]
        if ":" in body:
            key, value = body.split(":", 1)
            key = key.strip()
            if key:
                if key == "rate_hz" and key in meta and value.strip() != meta[key]:
                    raise TraceError(f"{name}:{i + 1}: metadata 'rate_hz' given twice with different values "
                                     f"({meta[key]!r} on line {meta_line[key]}, {value.strip()!r} here)")
                meta[key] = value.strip()
                meta_line[key] = i + 1
        i += 1
    while i < n_lines and not lines[i].strip():
        i += 1  # blank lines between metadata and header are harmless
    if i >= n_lines:
        raise TraceError(f"{name}:{n_lines if n_lines else 1}: empty trace: no header row")
    header_lineno = i + 1
    header = [h.strip() for h in lines[i].split(",")]
    cols: Dict[str, int] = {}
    for j, h in enumerate(header):
        if h in cols:
            raise TraceError(f"{name}:{header_lineno}: column '{h}' appears twice in the header")
        if h == "":
            continue  # an unnamed column is an unknown column
        cols[h] = j
    missing = [c for c in REQUIRED_COLUMNS if c not in cols]
    if missing:
        raise TraceError(f"{name}:{header_lineno}: header lacks required column(s) {', '.join(missing)}"
                         f" (header: {lines[i].strip()!r})")
    for group in (MAG_COLUMNS, QUAT_COLUMNS):
        have = [c for c in group if c in cols]
        if have and len(have) != len(group):
            raise TraceError(f"{name}:{header_lineno}: header has {', '.join(have)} but not "
                             f"{', '.join(c for c in group if c not in cols)}")
    if "rate_hz" in meta:
        try:
            rate = float(meta["rate_hz"].split()[0])
        except (ValueError, IndexError):
            rate = math.nan
        if not (math.isfinite(rate) and rate > 0):
            raise TraceError(f"{name}:{meta_line['rate_hz']}: metadata 'rate_hz: {meta['rate_hz']}' is not a "
                             "positive number")
        meta["rate_hz"] = meta["rate_hz"].split()[0]
    if "frame" in meta and meta["frame"].split()[:1] != ["ENU"]:
        # As the C reader (firmware/app/trace.c): traces are ENU (CONVENTIONS.md); another frame is not converted.
        raise TraceError(f"{name}:{meta_line['frame']}: metadata frame: '{meta['frame']}' is not supported "
                         "(traces are ENU, CONVENTIONS.md)")

    data = lines[i + 1:]
    first = i + 2  # line number of data[0]
    end = len(data)
    while end > 0 and not data[end - 1].strip():
        end -= 1  # trailing blank lines
    data = data[:end]
    ncol = len(header)
    n = len(data)

    wanted = list(REQUIRED_COLUMNS) + [c for c in OPTIONAL_COLUMNS if c in cols]
    if n == 0:
        values = np.zeros((0, len(wanted)))
    else:
        values = _fast_values(data, ncol, [cols[c] for c in wanted])
        if values is None:
            # Either malformed (the slow pass raises with the line and the problem) or a form numpy's parser
            # refuses but the format allows (e.g. a field of blanks): then the slow pass parses it.
            values = _slow_parse(data, first, ncol, header, name, [cols[c] for c in wanted])
    by = {c: values[:, k] for k, c in enumerate(wanted)}

    # Each check finds its first offending row; the earliest row of all is reported (as a one-pass reader would).
    problems: List[tuple] = []

    inf_rows, inf_cols = np.nonzero(np.isinf(values))  # never "not measured", always an error
    if inf_rows.size:
        r = int(inf_rows[0])
        c = wanted[int(inf_cols[0])]  # nonzero is row-major: the first bad row's first bad column
        problems.append((r, f"column '{c}': infinite value '{data[r].split(',')[cols[c]].strip()}'"))
    t = by["t"]
    bad_t = np.nonzero(np.isnan(t))[0]
    if bad_t.size:
        problems.append((int(bad_t[0]), "column 't' is empty or nan: every sample needs a time"))
    if n > 1:
        step = np.diff(t)
        back = np.nonzero(step <= 0)[0]  # NaN steps are the missing-time problem above
        if back.size:
            r = int(back[0]) + 1
            problems.append((r, f"t = {float(t[r])!r} does not increase (previous row t = {float(t[r - 1])!r})"))
    for label, group in _GROUPS:
        if group[0] not in by:
            continue
        g = np.stack([by[c] for c in group], axis=1)
        nan = np.isnan(g)
        partial = np.nonzero(nan.any(axis=1) & ~nan.all(axis=1))[0]
        if partial.size:
            r = int(partial[0])
            empty = [c for c, e in zip(group, nan[r]) if e]
            problems.append((r, f"{label} partly measured: {', '.join(empty)} empty or nan but not "
                                f"{', '.join(c for c, e in zip(group, nan[r]) if not e)}"))
    quat = None
    if "qw" in by:
        quat = np.stack([by[c] for c in QUAT_COLUMNS], axis=1)
        norm = np.linalg.norm(quat, axis=1)
        bad = np.nonzero(np.abs(norm - 1.0) > _QUAT_NORM_TOL)[0]  # NaN rows compare False: not measured
        if bad.size:
            r = int(bad[0])
            problems.append((r, f"truth quaternion has norm {norm[r]:.6g}, not 1"))
    moving = None
    if "moving" in by:
        mv = by["moving"]
        mv = np.where(np.isnan(mv), 0.0, mv)
        bad = np.nonzero((mv != 0.0) & (mv != 1.0))[0]
        if bad.size:
            r = int(bad[0])
            problems.append((r, f"column 'moving': '{data[r].split(',')[cols['moving']].strip()}' is not 0 or 1"))
        moving = mv == 1.0
    if problems:
        r, msg = min(problems, key=lambda p: p[0])
        raise TraceError(f"{name}:{first + r}: {msg}")
    mag = np.stack([by[c] for c in MAG_COLUMNS], axis=1) if "mx" in by else None
    return Trace(t=t.copy(), gyr=np.stack([by[c] for c in ("gx", "gy", "gz")], axis=1),
                 acc=np.stack([by[c] for c in ("ax", "ay", "az")], axis=1), mag=mag, quat=quat, moving=moving,
                 meta=meta)


def _fast_values(data: List[str], ncol: int, take: Sequence[int]) -> Optional[np.ndarray]:
    """Parse all rows at once with numpy's C parser; None when any row is malformed (the slow pass says where)."""
    counts = [s.count(",") for s in data]
    if min(counts) != ncol - 1 or max(counts) != ncol - 1:
        return None
    if any(not s.strip() or s.lstrip().startswith("#") for s in data):
        return None
    # Empty fields -> "nan" with plain replaces (a regex is 4x slower here); ",,," needs the second pass.
    text = ("\n" + "\n".join(data) + "\n").replace(",\n", ",nan\n").replace("\n,", "\nnan,")
    text = text.replace(",,", ",nan,").replace(",,", ",nan,")
    try:
        arr = np.loadtxt(io.StringIO(text), delimiter=",", comments=None, usecols=list(take), dtype=np.float64,
                         ndmin=2, encoding=None)
    except ValueError:
        return None
    if arr.shape != (len(data), len(take)):
        return None
    return arr


def _slow_parse(data: List[str], first: int, ncol: int, header: List[str], name: str,
                take: Sequence[int]) -> np.ndarray:
    """Row-by-row parse that names the first bad line and field."""
    out = np.empty((len(data), len(take)))
    known = set(REQUIRED_COLUMNS) | set(OPTIONAL_COLUMNS)
    for k, s in enumerate(data):
        lineno = first + k
        if not s.strip():
            raise TraceError(f"{name}:{lineno}: empty line inside the data")
        if s.lstrip().startswith("#"):
            raise TraceError(f"{name}:{lineno}: '#' line after the header (metadata must come first)")
        fields = s.split(",")
        if len(fields) != ncol:
            raise TraceError(f"{name}:{lineno}: {len(fields)} fields, the header has {ncol}")
        for j, f in enumerate(fields):
            if header[j] not in known:
                continue  # unknown columns are ignored whatever they hold
            v = f.strip()
            if v == "":
                continue
            try:
                if "_" in v:  # Python's float() takes "1_0"; strtod and numpy do not, nor does the format
                    raise ValueError(v)
                float(v)
            except ValueError:
                raise TraceError(f"{name}:{lineno}: column '{header[j]}': {v!r} is not a number") from None
        for m, j in enumerate(take):
            v = fields[j].strip()
            out[k, m] = float(v) if v else math.nan
    return out


def _fmt_block(a: np.ndarray, fmt: str) -> List[str]:
    """Format each row of a 2-D float array as comma-joined fields, empty where NaN."""
    if a.shape[1] == 0:
        return [""] * a.shape[0]
    row_fmt = ",".join([fmt] * a.shape[1])
    if fmt == "repr":
        out = [",".join(map(repr, r)) for r in a.tolist()]
    else:
        out = [row_fmt % tuple(r) for r in a.tolist()]
    # Only numbers reach here, so the only letters in the text are exponents and 'nan' (inf was refused).
    return [s.replace("nan", "") for s in out]


def write_trace(path: Union[str, "os.PathLike[str]", IO[str]], trace: Trace, *, exact: bool = False,
                source: Optional[str] = None) -> None:
    """Write ``trace`` as a trace file (path, ``-`` is not special; or an open text file).

    Metadata: ``source`` (argument, else ``trace.meta['source']``), ``rate_hz`` (meta, else the median step),
    ``frame: ENU``, then the other meta keys. ``t`` is written round-trip exact (shortest repr) so time steps are
    exact; the other fields with 9 significant digits (float32-exact, sub-µ relative), or round-trip exact with
    ``exact=True``. NaN is written as an empty field. Infinite values are refused with a ValueError.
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
    parts: List[List[str]] = []
    for label, a, cols in blocks:
        names.extend(cols)
        parts.append(_fmt_block(a, "repr" if (label == "t" or exact) else "%.9g"))
    if trace.moving is not None:
        names.append("moving")
        parts.append(["1" if m else "0" for m in trace.moving.tolist()])
    rows = [",".join(fields) for fields in zip(*parts)] if n else []
    out = "\n".join(head + [",".join(names)] + rows) + "\n"
    if isinstance(path, (str, os.PathLike)):
        with open(path, "w", encoding="utf-8", newline="\n") as f:
            f.write(out)
    else:
        path.write(out)


def _one_line(s: str) -> str:
    return " ".join(str(s).splitlines())
