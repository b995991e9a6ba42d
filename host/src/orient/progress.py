# SPDX-License-Identifier: MIT
"""Progress bars for the long jobs of ``orient`` and ``imusim`` (eval, plot of a large log, generate, import, allan).

One rule for every command: a bar goes to stderr only when stderr is a terminal and the command was not given
``--quiet``; it appears only once a job has run for ``DELAY_S`` (short jobs print nothing), and it is erased when
the job ends, so what a command prints is the same with or without it. Setting ``ORIENT_PROGRESS=0`` turns bars off,
``ORIENT_PROGRESS=1`` forces them on (e.g. to see them under a pager). Bars are drawn by tqdm when it is installed
(a dependency of the simulator and of the host's [plot] extra); without it a plain one-line bar is drawn.

    with bar(total=n, desc="simulating", quiet=args.quiet) as b:
        for chunk in ...:
            b.update(len(chunk))

    with file_bar(path, "reading") as b:          # bytes of a file
        read_trace(path, progress=b.update_to)
"""
from __future__ import annotations

import os
import sys
import time
from typing import IO, Iterable, Iterator, Optional, TypeVar

__all__ = ["Bar", "bar", "file_bar", "iterate", "enabled", "DELAY_S"]

DELAY_S = 1.0
T = TypeVar("T")


def enabled(quiet: bool = False, stream: Optional[IO[str]] = None) -> bool:
    """Whether a bar would be drawn on ``stream`` (default stderr)."""
    if quiet:
        return False
    env = os.environ.get("ORIENT_PROGRESS", "").strip()
    if env in ("0", "1"):
        return env == "1"
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class Bar:
    """A progress bar, or nothing (when not :func:`enabled`). Use as a context manager, or call :meth:`close`."""

    def __init__(self, total: Optional[float] = None, desc: str = "", unit: str = "it", unit_scale: bool = False,
                 quiet: bool = False, stream: Optional[IO[str]] = None, delay: float = DELAY_S):
        self.stream = sys.stderr if stream is None else stream
        self.on = enabled(quiet, self.stream)
        self.total = total
        self.n = 0
        self._tqdm = None
        self._plain_t0 = time.monotonic()
        self._plain_last = 0.0
        self._plain_drawn = False
        self.desc, self.unit, self.unit_scale, self.delay = desc, unit, unit_scale, delay
        if not self.on:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            return
        self._tqdm = tqdm(total=total, desc=desc, unit=unit, unit_scale=unit_scale, file=self.stream, delay=delay,
                          leave=False, dynamic_ncols=True, mininterval=0.2)

    def update(self, k: float = 1) -> None:
        """k more units done."""
        if not self.on:
            return
        self.n += k
        if self._tqdm is not None:
            self._tqdm.update(k)
        else:
            self._plain()

    def update_to(self, done: float, total: Optional[float] = None) -> None:
        """``done`` units of ``total`` (e.g. bytes of a file; the signature of the readers' ``progress``)."""
        if not self.on:
            return
        if total is not None and total != self.total:
            self.total = total
            if self._tqdm is not None:
                self._tqdm.total = total
                self._tqdm.refresh()
        self.update(done - self.n)

    def _plain(self) -> None:
        now = time.monotonic()
        if now - self._plain_t0 < self.delay or now - self._plain_last < 0.2:
            return
        self._plain_last = now
        if self.total:
            text = f"\r{self.desc}: {100.0 * self.n / self.total:5.1f}%"
        else:
            text = f"\r{self.desc}: {self.n:.0f} {self.unit}"
        self.stream.write(text + "\x1b[K")
        self.stream.flush()
        self._plain_drawn = True

    def close(self) -> None:
        if self._tqdm is not None:
            self._tqdm.close()
            self._tqdm = None
        elif self._plain_drawn:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._plain_drawn = False

    def __enter__(self) -> "Bar":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def bar(total: Optional[float] = None, desc: str = "", unit: str = "it", unit_scale: bool = False,
        quiet: bool = False, stream: Optional[IO[str]] = None) -> Bar:
    """A :class:`Bar` of ``total`` units (None: a counter)."""
    return Bar(total, desc, unit, unit_scale, quiet, stream)


def file_bar(path, desc: str, quiet: bool = False, stream: Optional[IO[str]] = None) -> Bar:
    """A bar over the bytes of a file (its size, where ``path`` names one; pass ``update_to`` to a reader)."""
    total = None
    if isinstance(path, (str, os.PathLike)):
        try:
            total = os.path.getsize(path)
        except OSError:
            total = None
    name = os.path.basename(os.fspath(path)) if isinstance(path, (str, os.PathLike)) else "stdin"
    return Bar(total, f"{desc} {name}", "B", True, quiet, stream)


def iterate(items: Iterable[T], total: Optional[int] = None, desc: str = "", quiet: bool = False,
            stream: Optional[IO[str]] = None) -> Iterator[T]:
    """Yield the items, with a bar counting them."""
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    with Bar(total, desc, quiet=quiet, stream=stream) as b:
        for x in items:
            yield x
            b.update(1)
