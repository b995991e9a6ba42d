# SPDX-License-Identifier: MIT
"""The one reader of Orient's CSV dialect: trace files, ``orient log`` files and ``orientd --replay`` output.

The dialect (../shared/CONVENTIONS.md, "Trace files"): UTF-8 (a BOM is skipped), LF or CRLF line ends; ``#`` lines
before the header carry ``key: value`` metadata (a ``#`` line without a key is a comment); one header row of column
names; then one row per sample, fields separated by ``,``, every row as many fields as the header. An empty field or
``nan`` (any case) means "not measured". Blank lines are allowed only at the end of the file.

:func:`read_table` is the shared machinery behind :func:`orient.trace.read_trace` and :func:`orient.trace.read_log`.
It reads the file in chunks of whole lines (``CHUNK_BYTES``), so the memory it needs beyond its result is bounded.
Each chunk is parsed by one of two paths that give the same values bit for bit and the same messages
(:func:`backend` says which one runs):

- where Orient's C library loads (liborient_capi / ``orient._capi``, found as :class:`orient.Estimator` finds it),
  by ``orient_csv_parse_block`` (firmware/app/csvparse.c): one pass over the bytes checks every row's field count,
  records the separators and parses each plain decimal (Clinger's fast path, else strtod: correctly rounded, so
  equal to ``float()``); the fields it hands back (``inf``, blanks, signed ``nan``, text) go to ``float()`` here;
- else (no compiler; ``ORIENT_CSV_C=0``; :data:`C_PARSER` False) by a vectorized numpy tokenizer and number
  parser (no Python per field):

- separators are found with one vectorized pass; the field count of every row is checked at once;
- each field's first 16 bytes are gathered as one 16-byte word; the characters are classified into bit masks
  (digits, ``.``, ``e``, sign) with 16-bit lookup tables, which checks the grammar ``[+-]digits[.digits][e[+-]d{1,3}]``;
- the mantissa digits are gathered right-aligned, the decimal point squeezed out, and eight digits at a time turned
  into an integer with the SWAR multiply-shift steps (as in simdjson / fast_float);
- the value is ``M * 10**E`` computed in float64 only where that is exact before the one rounding (Clinger's fast
  path: at most 15 significant digits, ``|E| <= 22``), so every value equals what ``float()`` gives.

Everything else -- an empty field, ``nan``, ``inf``, a field with blanks, 16 or more significant digits (round-trip
``repr`` output), text -- is converted by ``float()`` one field at a time. On either path, only a chunk whose rows do
not have the header's field count (or hold a blank or ``#`` line) is re-read line by line to name the first bad line and what is
wrong with it. Errors are :class:`CsvError` (a ``ValueError``) naming ``file:line`` and the problem.
"""
from __future__ import annotations

import ctypes
import io
import math
import os
import sys
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import IO, Callable, Deque, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = ["CsvError", "Table", "Chunk", "read_table", "parse_numbers", "backend", "CHUNK_BYTES"]

CHUNK_BYTES = 2 << 20
"""Bytes of whole lines parsed at a time (small enough for the temporaries to stay in cache; they are about
12x this)."""

PARSE_BATCH = 1 << 14
"""Fields given to :func:`parse_numbers` at a time: its temporaries (about 60 bytes a field) then fit in a CPU
cache, which makes it twice as fast as on a whole block."""

THREADS = 0
"""Threads that parse the blocks of a large file (0: two where there are two CPUs; 1: none)."""

C_PARSER: Optional[bool] = None
"""Parse blocks with the C library (``orient_csv_parse_block`` in liborient_capi / orient._capi): None: where it
loads (``ORIENT_CSV_C=0`` in the environment: never); False: never, numpy only; True: required (an error if it
does not load). Both paths give the same values, bit for bit, and the same messages."""

PathOrFile = Union[str, "os.PathLike[str]", IO[str], IO[bytes]]


_C_FN = None      # orient_csv_parse_block, once loaded
_C_COUNT = None   # orient_csv_count_lines
_C_TRIED = False  # whether loading it was tried
_C_WHY = ""       # why it is not used, for backend()


def _c_parser():
    """The C block parser where :data:`C_PARSER` allows it and the library loads (found as
    :func:`orient.estimator.library_path` finds it), else None."""
    global _C_FN, _C_COUNT, _C_TRIED, _C_WHY
    want = C_PARSER
    if want is None and os.environ.get("ORIENT_CSV_C", "1") == "0":
        want = False
        _C_WHY = "ORIENT_CSV_C=0"
    if want is False:
        return None
    if not _C_TRIED:
        _C_TRIED = True
        try:
            from . import estimator

            lib = estimator._load()
            fn, count = lib.orient_csv_parse_block, lib.orient_csv_count_lines
        except (estimator.EstimatorUnavailable, AttributeError, OSError) as e:
            _C_WHY = str(e) if not isinstance(e, AttributeError) else f"the C library has no CSV parser: {e}"
        else:
            vp, sz = ctypes.c_void_p, ctypes.c_size_t
            fn.restype = ctypes.c_int
            fn.argtypes = [ctypes.c_char_p, sz, sz, ctypes.c_int, vp, ctypes.c_int, vp, sz, vp, vp, sz, vp, vp, vp]
            count.restype = ctypes.c_size_t
            count.argtypes = [ctypes.c_char_p, ctypes.c_size_t]
            _C_FN, _C_COUNT = fn, count
    if _C_FN is None and want:
        raise RuntimeError(f"orient.csvio: the C parser is required (C_PARSER = True) but unavailable: {_C_WHY}")
    return _C_FN


def backend() -> str:
    """Which parser reads blocks: ``"C (PATH)"`` (the library's file) or ``"numpy (why)"``."""
    if _c_parser() is not None:
        from . import estimator

        return f"C ({estimator.library_path()})"
    return f"numpy ({_C_WHY or 'C parser disabled'})"


class CsvError(ValueError):
    """A malformed CSV file; the message names the file, the line (where there is one) and the problem."""


# ------------------------------------------------------------------------------------------------ lookup tables
def _tables():
    idx = np.arange(1 << 16, dtype=np.uint32)
    pop = np.zeros(1 << 16, dtype=np.uint8)
    for k in range(16):
        pop += ((idx >> k) & 1).astype(np.uint8)
    ctz = np.full(1 << 16, 16, dtype=np.uint8)  # index of the lowest set bit; 16 for none
    for k in range(15, -1, -1):
        ctz[((idx >> k) & 1) == 1] = k
    low = np.array([(1 << k) - 1 for k in range(17)], dtype=np.uint16)  # bits below k
    # 128-bit lane masks as (lo, hi) uint64 words: lanes 0..q inclusive (q = 16: none), and lanes >= 16 - n.
    upto = np.zeros((17, 2), dtype=np.uint64)
    for q in range(16):
        m = (1 << (8 * (q + 1))) - 1
        upto[q] = (m & 0xFFFFFFFFFFFFFFFF, m >> 64)
    tail = np.zeros((17, 2), dtype=np.uint64)
    for n in range(17):
        m = ((1 << 128) - 1) ^ ((1 << (8 * (16 - n))) - 1)
        tail[n] = (m & 0xFFFFFFFFFFFFFFFF, m >> 64)
    pow10 = np.array([10.0 ** k for k in range(23)])
    return pop, ctz, low, upto, tail, pow10


_POP, _CTZ, _LOW, _UPTO, _TAIL, _POW10 = _tables()
_HIGH = np.array([((1 << 16) - 1) ^ ((1 << (16 - k)) - 1) for k in range(17)], dtype=np.uint16)  # top k lanes
_FIRST = np.array([1 << (16 - k) if k else 0 for k in range(17)], dtype=np.uint16)  # lane of the first char
_UPTO16 = _UPTO.view("V16").reshape(17)
_TAIL16M = (_TAIL & np.uint64(0x0F0F0F0F0F0F0F0F)).view("V16").reshape(17)  # digit lanes as values (ASCII & 15)
_SCALE_Q = np.array([10.0 ** (15 - q) for q in range(16)] + [1.0])  # '.' in lane q: 15 - q digits after it
_SIGN2 = np.array([1.0, -1.0])  # one 16-byte item per row: a 1-D take is much faster than a 2-D one
_TAIL16 = _TAIL.view("V16").reshape(17)
_DIV = np.array([10.0 ** -k if k < 0 else 1.0 for k in range(-22, 23)])  # index e10 + 22
_MUL = np.array([10.0 ** k if k > 0 else 1.0 for k in range(-22, 23)])
_M1 = np.uint64(0x0F0F0F0F0F0F0F0F)
_M2 = np.uint64(0x00FF00FF00FF00FF)
_M3 = np.uint64(0x0000FFFF0000FFFF)
_K1, _K2, _K3 = np.uint64(2561), np.uint64(6553601), np.uint64(42949672960001)
_S8, _S16, _S32, _S56 = np.uint64(8), np.uint64(16), np.uint64(32), np.uint64(56)
_E8 = np.uint64(10 ** 8)
PAD = 16  # bytes of padding before and after a chunk, so 16-byte gathers never leave the buffer
_PADDING = bytes(PAD)
_BLANK = frozenset(b" \t\r\n\x0b\x0c")  # what bytes.rstrip() strips
_NL_PADDING = b"\n" + bytes(PAD)


def _eight_digits_masked(w: np.ndarray) -> np.ndarray:
    """As :func:`_eight_digits`, of bytes that are digit values already (0..9)."""
    w = (w * _K1) >> _S8
    w = ((w & _M2) * _K2) >> _S16
    return ((w & _M3) * _K3) >> _S32


def _eight_digits(w: np.ndarray) -> np.ndarray:
    """SWAR: eight digit values (0..9, one per byte, first byte most significant) to their integer."""
    w = ((w & _M1) * _K1) >> _S8
    w = ((w & _M2) * _K2) >> _S16
    return ((w & _M3) * _K3) >> _S32


def _pack(grid_bool: np.ndarray) -> np.ndarray:
    """(F, 16) bools -> (F,) uint16 bit masks, bit k = column k."""
    return np.packbits(grid_bool.reshape(-1), bitorder="little").view(np.uint16)


def parse_simple(buf: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The common case, fast: ``[-]digits[.digits]`` of at most 16 characters and 15 digits (what printf's
    ``%.9g`` / ``%f`` and ``repr`` write for most values). Returns (values, slow) as :func:`parse_numbers`, whose
    forms (exponents, a ``+``, ...) this one hands back as slow.

    The 16 bytes that end where the field ends are gathered as one word, so the field sits right-aligned in it;
    the lanes left of the ``.`` move up one lane (the point squeezed out), the digit lanes are kept, and eight
    digits at a time become an integer M; the value is M / 10**(digits after the point), exact (M < 2**53).
    """
    n = len(starts)
    values = np.empty(n, dtype=np.float64)
    if n == 0:
        return values, np.zeros(0, dtype=np.int64)
    words = np.ndarray((len(buf) - 15,), dtype="V16", buffer=buf, strides=(1,))
    w = words[starts + lengths - 16]
    g = w.view(np.uint8).reshape(n, 16)
    ln = np.minimum(lengths, 16).astype(np.uint8)
    inside = np.take(_HIGH, ln)
    dig = _pack((g - np.uint8(48)) < 10) & inside
    dot = _pack(g == 46) & inside
    neg = _pack(g == 45) & inside
    del g
    # Every character a digit, a '.' or a '-'; the '-' only first; at most one '.'; 1..15 digits; <= 16 chars.
    bad = ((dig | dot | neg) ^ inside) | (neg & ~np.take(_FIRST, ln)) | (dot & (dot - np.uint16(1)))
    nd = np.take(_POP, dig)
    ok = (bad == 0) & ((nd - np.uint8(1)) < 15) & (lengths <= 16)
    q = np.take(_CTZ, dot)                              # the '.' lane; 16: none
    w = w.view(np.uint64).reshape(n, 2)
    sh = w << _S8
    sh[:, 1] |= w[:, 0] >> _S56
    keep = np.take(_UPTO16, q).view(np.uint64).reshape(n, 2)
    w &= ~keep
    sh &= keep
    w |= sh
    del sh, keep
    w &= np.take(_TAIL16M, nd).view(np.uint64).reshape(n, 2)  # the digit lanes, as digit values
    w = _eight_digits_masked(w)
    m = w[:, 0] * _E8 + w[:, 1]
    del w
    np.divide(m.astype(np.float64), np.take(_SCALE_Q, q), out=values)
    values *= np.take(_SIGN2, (neg != 0).view(np.uint8))  # the sign (of zero too: "-0" -> -0.0, as float())
    empty = ln == 0
    values[empty] = np.nan
    slow = np.flatnonzero(~(ok | empty))
    return values, slow


def parse_numbers(buf: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Parse the decimal numbers ``buf[starts[i] : starts[i] + lengths[i]]``.

    ``buf`` is a uint8 array with at least ``PAD`` bytes before the first field and after the last one. Returns
    (values, slow): float64 values, exact (equal to ``float()`` of the text), 0-length fields NaN; ``slow`` the
    indices of the fields this vectorized parser does not take (their values are undefined: convert them with
    ``float()``). It takes ``[+-]digits[.digits][(e|E)[+-]d{1,3}]`` of at most 16 characters and 15 mantissa
    digits whose value is exact by Clinger's fast path (decimal exponent within +-22).
    """
    n = len(starts)
    values = np.empty(n, dtype=np.float64)
    if n == 0:
        return values, np.zeros(0, dtype=np.int64)
    words = np.ndarray((len(buf) - 15,), dtype="V16", buffer=buf, strides=(1,))
    g = words[starts].view(np.uint8).reshape(n, 16)
    ln = np.minimum(lengths, 16).astype(np.uint8)
    inside = np.take(_LOW, ln)
    dig = _pack((g - np.uint8(48)) < 10)
    dot = _pack(g == 46)
    exp = _pack((g | np.uint8(32)) == 101)
    neg = _pack(g == 45)
    sgn = _pack(g == 43) | neg
    del g
    dig &= inside
    dot &= inside
    exp &= inside
    neg &= inside
    sgn &= inside
    ok = (dig | dot | exp | sgn) == inside
    ok &= (lengths <= 16) & (ln > 0)
    ok &= ((dot & (dot - np.uint16(1))) | (exp & (exp - np.uint16(1)))) == 0  # at most one '.' and one 'e'
    e_pos = np.minimum(np.take(_CTZ, exp), ln)          # mantissa end (the field end without an exponent)
    mant = np.take(_LOW, e_pos)
    ok &= (sgn & ~(np.uint16(1) | (exp << np.uint16(1)))) == 0  # a sign first or right after the 'e'
    ok &= (dot & ~mant) == 0
    nd = np.take(_POP, dig & mant)
    ok &= (nd > 0) & (nd <= 15)
    dot_pos = np.minimum(np.take(_CTZ, dot), e_pos)    # no '.': a virtual one at the mantissa end
    nf = e_pos.astype(np.int16) - dot_pos.astype(np.int16) - 1
    np.maximum(nf, 0, out=nf)                 # digits after the point
    e10 = -nf
    has_exp = np.flatnonzero((exp != 0) & ok)
    if len(has_exp):
        # At most three exponent digits, at the end of the field; its sign right after the 'e'.
        k = has_exp
        ne = _POP[dig[k] & ~mant[k]].astype(np.int16)
        end = starts[k] + lengths[k]
        d1 = buf[end - 1].astype(np.int16) - 48
        d2 = np.where(ne >= 2, buf[end - 2].astype(np.int16) - 48, 0)
        d3 = np.where(ne >= 3, buf[end - 3].astype(np.int16) - 48, 0)
        ea = d1 + 10 * d2 + 100 * d3
        eneg = (neg[k] >> (e_pos[k].astype(np.uint16) + np.uint16(1))) & np.uint16(1)
        e10[k] += np.where(eneg != 0, -ea, ea)
        ok[k] &= (ne >= 1) & (ne <= 3)
    ok &= (e10 >= -22) & (e10 <= 22)
    # Mantissa: the 16 bytes ending at the mantissa's end, the lanes left of the '.' moved up one lane (the point
    # squeezed out), the digit lanes kept, eight digits at a time to an integer.
    w = words[starts + e_pos - 16].view(np.uint64).reshape(n, 2)
    sh = w << _S8
    sh[:, 1] |= w[:, 0] >> _S56
    keep = np.take(_UPTO16, dot_pos.astype(np.int16) - e_pos + 16).view(np.uint64).reshape(n, 2)
    w &= ~keep
    sh &= keep
    w |= sh
    del sh, keep
    w &= np.take(_TAIL16, nd).view(np.uint64).reshape(n, 2)
    w &= _M1
    w = _eight_digits(w)
    m = w[:, 0] * _E8 + w[:, 1]
    del w
    v = m.astype(np.float64)
    v *= 1.0 - 2.0 * (neg & np.uint16(1))     # the sign (of zero too, as float() gives "-0" -> -0.0)
    # One exact division or multiplication by a power of ten (no masked ufuncs: both tables, one of them 1).
    ix = (np.clip(e10, -22, 22) + 22).astype(np.intp)
    np.divide(v, np.take(_DIV, ix), out=values)
    values *= np.take(_MUL, ix)
    values[ln == 0] = np.nan
    slow = np.flatnonzero(~ok & (ln > 0))
    return values, slow


def _float_or_none(text: str) -> Optional[float]:
    """float() of a field as the dialect allows it: blanks around it ignored, empty = NaN, no '_' digit groups."""
    v = text.strip()
    if v == "":
        return math.nan
    if "_" in v:  # Python's float() takes "1_0"; strtod and numpy do not, nor does the format
        return None
    try:
        return float(v)
    except ValueError:
        return None


# ------------------------------------------------------------------------------------------------ the reader
@dataclass
class Chunk:
    """One parsed block of rows, handed to the ``check`` callback of :func:`read_table` before it is stored."""

    name: str                           # the file's name (for messages)
    first_line: int                     # file line number of row 0
    values: Dict[str, np.ndarray]       # parsed column name -> (rows,) float64, NaN where empty
    _index: Dict[str, int] = field(default_factory=dict)  # column name -> header index
    _data: bytes = b""
    _ends: Optional[np.ndarray] = None  # (rows, ncol) separator positions
    maybe_inf: bool = True              # False: every value came from the vectorized parsers (finite or NaN)

    def __len__(self) -> int:
        return 0 if self._ends is None else int(self._ends.shape[0])

    def col(self, name: str) -> int:
        """Header index of a column."""
        return self._index[name]

    def raw(self, row: int, col: int) -> str:
        """The text of field ``col`` (header index) on ``row``, blanks stripped (for messages)."""
        e = self._ends
        start = PAD if (row == 0 and col == 0) else int(e[row, col - 1] + 1 if col else e[row - 1, -1] + 1)
        return self._data[start:int(e[row, col])].decode("utf-8", "replace").strip()


@dataclass
class Table:
    """What :func:`read_table` read: metadata, header and the kept columns."""

    name: str
    meta: Dict[str, str]
    meta_lines: List[Tuple[int, str, str]]   # (line, key, value) of every metadata line, in order
    header: List[str]
    header_line: int
    columns: Dict[str, np.ndarray] = field(default_factory=dict)  # name -> (N,) float64
    rows: int = 0
    first_line: int = 0                      # line number of the first data row
    text_columns: List[str] = field(default_factory=list)  # lenient columns dropped because they hold text
    groups: Dict[str, np.ndarray] = field(default_factory=dict)  # group name -> (N, k); its columns are views


class _Source:
    """Bytes of a path or an open file, in blocks; the file's size where known (for progress)."""

    def __init__(self, path_or_file: PathOrFile, name: Optional[str]):
        self.close = False
        self.size: Optional[int] = None
        if isinstance(path_or_file, (str, os.PathLike)):
            self.name = name or os.fspath(path_or_file)
            try:
                self.f: IO = open(os.fspath(path_or_file), "rb")
            except OSError as e:
                raise CsvError(f"{self.name}: cannot read: {e.strerror or e}") from None
            self.close = True
            try:
                self.size = os.fstat(self.f.fileno()).st_size
            except OSError:
                self.size = None
        else:
            nm = getattr(path_or_file, "name", None)
            self.name = name or (str(nm) if isinstance(nm, (str, os.PathLike)) else "<stream>")
            f = path_or_file
            if isinstance(f, io.TextIOBase) and hasattr(f, "buffer"):
                try:
                    f = f.buffer  # sys.stdin and files opened in text mode: read their bytes
                except (AttributeError, ValueError):
                    pass
            self.f = f

    def read(self, n: int) -> bytes:
        try:
            got = self.f.read(n)
        except OSError as e:
            raise CsvError(f"{self.name}: cannot read: {e.strerror or e}") from None
        if isinstance(got, str):
            got = got.encode("utf-8", "surrogatepass")
        return got

    def done(self) -> None:
        if self.close:
            self.f.close()


def _normalize(block: bytes) -> bytes:
    if b"\r" in block:
        block = block.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    return block


def _check_utf8(block: bytes, name: str, first_line: int) -> None:
    if not block.isascii():
        try:
            block.decode("utf-8")
        except UnicodeDecodeError as e:
            line = first_line + block[: e.start].count(b"\n")
            raise CsvError(f"{name}:{line}: not UTF-8 text ({e.reason})") from None


_TUNED = False


def _tune_allocator() -> None:
    """Once per process, on glibc: keep freed blocks of up to 16 MiB in the heap (mallopt M_MMAP_THRESHOLD 16 MiB,
    M_TRIM_THRESHOLD 32 MiB) instead of returning each block's temporaries to the system and faulting them in
    again for the next block -- a page fault per 4 KiB, which took a third of the time of reading a large file here
    (1 M rows: 180k faults, 0.8 s; tuned: 16k, 0.1 s). The defaults adapt up to that anyway, but only after many
    frees. ``ORIENT_MALLOPT=0`` leaves the allocator alone."""
    global _TUNED
    if _TUNED:
        return
    _TUNED = True
    if os.environ.get("ORIENT_MALLOPT", "1") == "0" or not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import ctypes.util

        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return  # not glibc (musl has no mallopt): nothing to tune
    M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
    mallopt(M_MMAP_THRESHOLD, 16 << 20)
    mallopt(M_TRIM_THRESHOLD, 32 << 20)


def read_table(path_or_file: PathOrFile, *, name: Optional[str] = None,
               header_check: Optional[Callable[[Table], None]] = None,
               want: Optional[Callable[[List[str]], Sequence[str]]] = None,
               strict: Sequence[str] = (), check: Optional[Callable[[Chunk], None]] = None,
               keep: Optional[Sequence[str]] = None, progress: Optional[Callable[[int, Optional[int]], None]] = None,
               what: str = "file", groups: Optional[Dict[str, Sequence[str]]] = None,
               chunk_bytes: int = CHUNK_BYTES) -> Table:
    """Read a CSV file of the dialect.

    ``header_check(table)`` runs on the metadata and header (raise :class:`CsvError` to refuse them);
    ``want(header)`` names the columns to parse (default: all named ones); of those, the ``strict`` ones must hold
    numbers everywhere (else an error naming the line), a lenient one that holds text is dropped (listed in
    ``text_columns``). ``check(chunk)`` sees every block of parsed rows, in order (raise to refuse a row); ``keep``
    names the parsed columns the result holds (default: all parsed), so a caller can check more columns than it
    keeps in memory. ``progress(bytes_done, bytes_total)`` is called after each block. ``what`` names the kind of
    file in the message for a file without a header ("empty trace: no header row"). ``groups`` (name -> column
    names) stores kept columns side by side in one (N, k) array per group (``Table.groups``; the columns are views).
    """
    src = _Source(path_or_file, name)
    if src.size is None or src.size > 8 * chunk_bytes:
        _tune_allocator()
    try:
        return _read(src, header_check, want, strict, check, keep, progress, what, groups, chunk_bytes)
    finally:
        src.done()


def _read(src: _Source, header_check, want, strict, check, keep, progress, what, groups, chunk_bytes) -> Table:
    name = src.name
    # The head: metadata lines and the header row (read until a non-'#', non-blank line is complete).
    raw = b""
    at_eof = False
    header_at = None
    while True:
        if raw.startswith(b"\xef\xbb\xbf"):
            raw = raw[3:]
        if not at_eof and (not raw or raw.endswith(b"\r")):
            lines = []
        else:
            lines = _normalize(raw).split(b"\n")
        complete = lines if at_eof else lines[:-1]
        header_at = next((k for k, ln in enumerate(complete) if ln.strip() and not ln.lstrip().startswith(b"#")),
                         None)
        if header_at is not None or at_eof:
            break
        more = src.read(1 << 16)
        if not more:
            at_eof = True
        raw += more
    done_bytes = len(raw)
    head_lines = complete[: header_at + 1] if header_at is not None else complete
    head_bytes = b"\n".join(head_lines)
    _check_utf8(head_bytes, name, 1)
    text_lines = head_bytes.decode("utf-8").split("\n")
    if header_at is None:
        n_lines = len(text_lines) - (1 if text_lines and text_lines[-1] == "" else 0)
        raise CsvError(f"{name}:{max(n_lines, 1)}: empty {what}: no header row")
    meta: Dict[str, str] = {}
    meta_lines: List[Tuple[int, str, str]] = []
    for k, ln in enumerate(text_lines[:header_at]):
        body = ln.strip()
        if body.startswith("#") and ":" in body:
            key, value = body[1:].split(":", 1)
            key = key.strip()
            if key:
                meta[key] = value.strip()
                meta_lines.append((k + 1, key, value.strip()))
    header_line = header_at + 1
    header = [h.strip().strip('"').strip() for h in text_lines[header_at].split(",")]
    table = Table(name, meta, meta_lines, header, header_line)
    seen: Dict[str, int] = {}
    for j, h in enumerate(header):
        if h and h in seen:
            raise CsvError(f"{name}:{header_line}: column '{h}' appears twice in the header")
        seen[h] = j
    if header_check is not None:
        header_check(table)
    names = [h for h in header if h] if want is None else list(want(header))
    cols = [seen[c] for c in names]
    order = sorted(range(len(cols)), key=lambda i: cols[i])
    names = [names[i] for i in order]
    cols = [cols[i] for i in order]
    strict_set = set(strict)
    keep_set = set(names if keep is None else keep)
    ncol = len(header)
    table.first_line = header_line + 1

    store = _Store([c for c in names if c in keep_set], groups or {}, src.size)
    text_cols: set = set()
    pending = b"\n".join(lines[header_at + 1:])  # normalized bytes after the header row
    line_no = header_line + 1                    # file line number of pending's first line
    rows_total = 0
    need_more = False
    # Blocks are parsed by a few threads (numpy releases the GIL in its loops) and handed on in file order, so the
    # checks see the rows in order and the first bad block in the file is the one reported.
    # Each block in flight holds about 10x its size in temporaries: threads only for files much larger than that.
    workers = THREADS if THREADS > 0 else min(2, os.cpu_count() or 1)
    big = src.size is not None and src.size > 32 * chunk_bytes
    pool = ThreadPoolExecutor(workers) if workers > 1 and big else None
    queue: Deque = deque()

    def submit(body, first: int, nrows: int):
        args = (b"".join((_PADDING, body, _NL_PADDING)), first, nrows, ncol, header, names, cols, strict_set,
                text_cols, name)
        return pool.submit(_parse_block, *args) if pool is not None else _parse_block(*args)

    def finish(item) -> None:
        nonlocal rows_total
        job, first, done = item
        vals, nrows, ends, data, matrix, maybe_inf = job.result() if pool is not None else job
        if check is not None:
            check(Chunk(name, first, vals, seen, data, ends, maybe_inf))
        store.add(matrix, names, nrows, len(data))
        rows_total += nrows
        if progress is not None:
            progress(done, src.size)

    try:
        while True:
            while not at_eof and (need_more or len(pending) < chunk_bytes):
                more = src.read(chunk_bytes)
                need_more = False
                if not more:
                    at_eof = True
                    break
                done_bytes += len(more)
                pending += more
            # The block is pending[:cut] (whole lines), used in place: one copy of it is made (padded, for the
            # parser), none for slicing or stripping.
            if at_eof:
                cut, rest = len(pending), b""
            else:
                cut = pending.rfind(b"\n") + 1
                if cut == 0:
                    need_more = True
                    continue
                rest = pending[cut:]
            block = pending
            if b"\r" in block:
                block = _normalize(block[:cut])
                cut = len(block)
            pending = rest
            end = cut
            while end and block[end - 1] in _BLANK:
                end -= 1
            if end:
                if not block.isascii():
                    _check_utf8(block[:end], name, line_no)
                # the rows (memchr in C, without the GIL, where the C parser is used; bytes.count is slower)
                nrows = (_C_COUNT(block, end) if _c_parser() is not None else block.count(b"\n", 0, end)) + 1
                queue.append((submit(memoryview(block)[:end], line_no, nrows), line_no, done_bytes - len(pending)))
                line_no += nrows
                while len(queue) > (workers if pool is not None else 0):
                    finish(queue.popleft())
            if at_eof:
                break
            # Blank lines at the end of a block: an error only if more data follows them, so they go back in
            # front of the rest (the next block then starts with them and the row pass names the first one).
            tail = block[end:cut]
            held = tail[tail.find(b"\n") + 1:] if end else tail
            del block
            if held:
                pending = held + pending
                need_more = not end  # a block of blank lines only: read on, or this would never end
        while queue:
            finish(queue.popleft())
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    if progress is not None:
        progress(done_bytes, src.size)
    table.rows = rows_total
    table.columns, table.groups = store.result(text_cols)
    table.text_columns = [c for c in names if c in text_cols]
    return table


class _Store:
    """The kept columns, filled block by block into arrays allocated once for the whole file (sized from the file's
    size and the first block's bytes per row, grown by half where that was short), so the result costs no
    concatenation; columns of a group share one (N, k) array."""

    def __init__(self, names: List[str], groups: Dict[str, Sequence[str]], size: Optional[int]):
        self.names = names
        self.size = size
        self.groups = {g: list(cols) for g, cols in groups.items() if all(c in names for c in cols)}
        self.where: Dict[str, Tuple[str, int]] = {}
        for g, cols in self.groups.items():
            for k, c in enumerate(cols):
                self.where[c] = (g, k)
        self.arrays: Dict[str, np.ndarray] = {}
        self.n = 0
        self.cap = 0
        self.bytes_done = 0

    def _alloc(self, cap: int) -> None:
        new: Dict[str, np.ndarray] = {}
        for g, cols in self.groups.items():
            new[g] = np.empty((cap, len(cols)))
        for c in self.names:
            if c not in self.where:
                new[c] = np.empty(cap)
        for key, a in self.arrays.items():
            new[key][:self.n] = a[:self.n]
        self.arrays = new
        self.cap = cap

    def add(self, matrix: np.ndarray, order: List[str], nrows: int, nbytes: int) -> None:
        """Store a block's parsed (rows, len(order)) values; a group's columns, adjacent in the file as they
        usually are, go in one copy."""
        self.bytes_done += nbytes
        if self.n + nrows > self.cap:
            if self.cap == 0 and self.size:
                est = int(self.size / max(nbytes / max(nrows, 1), 1.0) * 1.05) + 16
            else:
                est = int(self.cap * 1.5)
            self._alloc(max(est, self.n + nrows))
        n0, n1 = self.n, self.n + nrows
        pos = {c: m for m, c in enumerate(order)}
        for g, cols in self.groups.items():
            ix = [pos[c] for c in cols]
            if ix == list(range(ix[0], ix[0] + len(ix))):
                self.arrays[g][n0:n1] = matrix[:, ix[0]:ix[0] + len(ix)]
            else:
                self.arrays[g][n0:n1] = matrix[:, ix]
        for c in self.names:
            if c not in self.where:
                self.arrays[c][n0:n1] = matrix[:, pos[c]]
        self.n = n1

    def result(self, text_cols: set) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
        if self.cap == 0:
            self._alloc(0)
        groups = {g: self.arrays[g][:self.n] for g in self.groups}
        cols: Dict[str, np.ndarray] = {}
        for c in self.names:
            if c in text_cols:
                continue
            if c in self.where:
                g, k = self.where[c]
                cols[c] = groups[g][:, k]
            else:
                cols[c] = self.arrays[c][:self.n]
        self.arrays = {}
        return cols, groups


def _parse_block(data: bytes, first_line: int, nrows: int, ncol: int, header: List[str], names: List[str],
                 cols: List[int], strict: set, text_cols: set, name: str):
    """Parse a block of whole lines (each ending with LF) between PAD zero bytes on either side; returns
    ({name: (rows,) values}, rows, ends, data, (rows, k) values, maybe_inf), positions counted in the padded data.
    By the C parser where the library loads (:func:`backend`), else by numpy; both give the same bits."""
    fn = _c_parser()
    if fn is not None:
        got = _parse_block_c(fn, data, first_line, nrows, ncol, header, names, cols, strict, text_cols, name)
        if got is not None:
            return got
    return _parse_block_numpy(data, first_line, nrows, ncol, header, names, cols, strict, text_cols, name)


def _parse_block_c(fn, data: bytes, first_line: int, nrows: int, ncol: int, header: List[str], names: List[str],
                   cols: List[int], strict: set, text_cols: set, name: str):
    """:func:`_parse_block` by ``orient_csv_parse_block`` (firmware/app/csvparse.c): one pass over the bytes
    checks every row's field count, records the separators and parses the plain decimals (Clinger's fast path,
    else strtod); the fields it leaves (``inf``, blanks, text, ...) go to ``float()`` here, as on the numpy path.
    None where it hands the block back (more such fields than it keeps), so numpy parses it."""
    k = len(cols)
    keep = np.full(ncol, -1, dtype=np.intc)
    keep[cols] = np.arange(k, dtype=np.intc)
    ends = np.empty((nrows, ncol), dtype=np.int32)
    vals = np.empty((nrows, max(k, 1)))
    slow = np.empty(max(nrows * k, 1), dtype=np.int64)  # pages untouched unless written: costs nothing
    nslow, rows, err = ctypes.c_size_t(), ctypes.c_size_t(), ctypes.c_size_t()
    rc = fn(data, PAD, len(data) - 2 * PAD, ncol, keep.ctypes.data, k, vals.ctypes.data, nrows, ends.ctypes.data,
            slow.ctypes.data, len(slow), ctypes.byref(nslow), ctypes.byref(rows), ctypes.byref(err))
    if rc == 1 or (rc == 0 and rows.value != nrows):
        # A row without the header's field count: the row pass names the first bad line (and what is wrong).
        _row_by_row(data[PAD:-PAD], first_line, ncol, header, name, strict)
        line = first_line + data.count(b"\n", PAD, err.value)
        raise CsvError(f"{name}:{line}: row does not have the header's {ncol} fields")  # not reached
    if rc != 0:
        return None
    vals = vals[:, :k]
    slow = slow[:nslow.value]
    if len(slow):
        r, m = np.divmod(slow, k)
        j = np.asarray(cols, dtype=np.int64)[m]
        stop = ends[r, j].astype(np.int64)
        start = np.where(j > 0, ends[r, np.maximum(j - 1, 0)] + 1,
                         np.where(r > 0, ends[np.maximum(r - 1, 0), -1] + 1, PAD)).astype(np.int64)
        _convert_slow(data, vals.reshape(-1), slow, start, stop - start, names, strict, text_cols, name, first_line)
    return {c: vals[:, m] for m, c in enumerate(names)}, nrows, ends, data, vals, bool(len(slow))


def _convert_slow(data: bytes, vals: np.ndarray, slow: np.ndarray, starts: np.ndarray, lengths: np.ndarray,
                  names: List[str], strict: set, text_cols: set, name: str, first_line: int) -> None:
    """The fields the vectorized parsers leave (``vals.ravel()[slow]``, text ``data[starts:starts+lengths]``) by
    ``float()``; a field that is not a number stops the read in a strict column, else drops its column."""
    k = len(names)
    bad: List[Tuple[int, int, int]] = []
    for f, st, ln in zip(slow.tolist(), starts.tolist(), lengths.tolist()):
        v = _float_or_none(data[st:st + ln].decode("utf-8", "replace"))
        if v is None:
            bad.append((f, st, ln))
            vals[f] = math.nan
        else:
            vals[f] = v
    for f, st, ln in bad:
        c = names[f % k]
        if c in strict:
            raw = data[st:st + ln].decode("utf-8", "replace").strip()
            raise CsvError(f"{name}:{first_line + f // k}: column '{c}': {raw!r} is not a number")
        text_cols.add(c)


def _parse_block_numpy(data: bytes, first_line: int, nrows: int, ncol: int, header: List[str], names: List[str],
                       cols: List[int], strict: set, text_cols: set, name: str):
    """:func:`_parse_block` by numpy (the path without the C library)."""
    buf = np.frombuffer(data, dtype=np.uint8)
    sep = np.flatnonzero((buf == 44) | (buf == 10)).astype(np.int32)  # in a block: int32 halves the memory
    if len(sep) != nrows * ncol or not (buf[sep[ncol - 1::ncol]] == 10).all():
        _row_by_row(data[PAD:-PAD], first_line, ncol, header, name, strict)
        raise CsvError(f"{name}:{first_line}: malformed rows")  # not reached: the row pass names the line
    ends = sep.reshape(nrows, ncol)
    del sep
    k = len(cols)
    if k == 0:
        return {}, nrows, ends, data, np.zeros((nrows, 0)), False
    if k == ncol:  # every column (a trace with only its own columns): the fields are the separators' gaps
        flat = ends.reshape(-1)
        starts = np.empty(len(flat), dtype=np.int32)
        starts[0] = PAD
        np.add(flat[:-1], 1, out=starts[1:])
        lengths = flat - starts
    else:
        e = ends[:, cols]
        s = np.empty_like(e)
        for m, j in enumerate(cols):
            if j == 0:
                s[0, m] = PAD
                s[1:, m] = ends[:-1, -1] + 1
            else:
                s[:, m] = ends[:, j - 1] + 1
        lengths = (e - s).ravel()
        starts = s.ravel()
        del s, e
    vals = np.empty(len(starts))
    slows = []
    for b0 in range(0, len(starts), PARSE_BATCH):  # batches whose temporaries stay in the CPU's cache
        v, sl = parse_simple(buf, starts[b0:b0 + PARSE_BATCH], lengths[b0:b0 + PARSE_BATCH])
        vals[b0:b0 + PARSE_BATCH] = v
        if len(sl):
            slows.append(sl + b0)
    slow = np.concatenate(slows) if slows else np.zeros(0, dtype=np.int64)
    if len(slow):
        # Exponents and the other forms: the general vectorized parser; what it does not take goes to float().
        v, sl = parse_numbers(buf, starts[slow], lengths[slow])
        vals[slow] = v
        slow = slow[sl]
    del buf
    if len(slow):
        _convert_slow(data, vals, slow, starts[slow], lengths[slow], names, strict, text_cols, name, first_line)
    vals = vals.reshape(nrows, k)
    # views: the store copies them; only float() (the slow fields) can give an infinite value
    return {c: vals[:, m] for m, c in enumerate(names)}, nrows, ends, data, vals, bool(len(slow))


def _row_by_row(data: bytes, first_line: int, ncol: int, header: List[str], name: str, strict: set) -> None:
    """Name the first bad line of a block whose rows do not all have the header's field count."""
    text = data.decode("utf-8", "replace")
    for k, s in enumerate(text.split("\n")[:-1]):
        lineno = first_line + k
        if not s.strip():
            raise CsvError(f"{name}:{lineno}: empty line inside the data")
        if s.lstrip().startswith("#"):
            raise CsvError(f"{name}:{lineno}: '#' line after the header (metadata must come first)")
        fields = s.split(",")
        if len(fields) != ncol:
            raise CsvError(f"{name}:{lineno}: {len(fields)} fields, the header has {ncol}")
        for j, f in enumerate(fields):
            if header[j] in strict and _float_or_none(f) is None:
                raise CsvError(f"{name}:{lineno}: column '{header[j]}': {f.strip()!r} is not a number")
