# SPDX-License-Identifier: MIT
"""Byte transports for the host tool: a serial port, a pyserial URL, a captured file or stdin.

``open_link(spec)`` takes what a user types after ``--port``:
- a serial device (``/dev/ttyUSB0``, ``COM3``, a pty slave such as ``/dev/pts/5``),
- a pyserial URL (``loop://``, ``socket://host:port``, ``rfc2217://...``; see pyserial's ``serial_for_url``),
- ``-`` for stdin, or the path of a regular file holding a captured byte stream (read once, then end of stream).
pyserial is imported only when a port or URL is opened, so offline commands work without it.
"""
from __future__ import annotations

import os
import select
import stat
import sys
from typing import Optional


class EndOfStream(Exception):
    """The stream ended: end of file, or the port went away (cable pulled, pty closed). The message says which."""


class LinkError(Exception):
    """The link could not be opened or used; the message names it and says why."""


class Link:
    """read() returns the bytes available within ``timeout`` seconds (b'' if none); raises EndOfStream at the end."""

    name = ""
    writable = False

    def read(self) -> bytes:
        raise NotImplementedError

    def write(self, data: bytes) -> None:
        raise LinkError(f"{self.name}: cannot send on this input (a file or stdin is read-only)")

    def close(self) -> None:
        pass

    def __enter__(self) -> "Link":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class SerialLink(Link):
    writable = True

    def __init__(self, spec: str, baud: int, timeout: float, port=None):
        self.name = spec
        self.timeout = timeout
        if port is not None:  # an already open pyserial object (tests inject loop:// ports this way)
            self.port = port
            return
        try:
            import serial  # lazy: pyserial is needed only for ports
        except ImportError:
            raise LinkError(f"{spec}: pyserial is not installed (pip install pyserial)") from None

        try:
            self.port = serial.serial_for_url(spec, baudrate=baud, timeout=timeout, exclusive=None)
        except (serial.SerialException, ValueError, OSError) as e:
            raise LinkError(f"cannot open {spec}: {e}") from None

    def read(self) -> bytes:
        import serial

        try:
            waiting = self.port.in_waiting
            return self.port.read(max(1, min(waiting, 1 << 16)))
        except serial.SerialException as e:
            raise EndOfStream(f"{self.name}: the port went away ({e})") from None
        except OSError as e:
            raise EndOfStream(f"{self.name}: read failed ({e.strerror or e})") from None
        except (TypeError, AttributeError):
            # pyserial raises these from read() after a concurrent close
            raise EndOfStream(f"{self.name}: the port was closed") from None

    def write(self, data: bytes) -> None:
        import serial

        try:
            self.port.write(data)
            self.port.flush()
        except (serial.SerialException, OSError) as e:
            raise LinkError(f"{self.name}: write failed ({e})") from None

    def close(self) -> None:
        try:
            self.port.close()
        except Exception:  # closing a port that already went away must not mask the real error
            pass


class FdLink(Link):
    """A file (read to its end) or stdin / a pipe (read until EOF), with select() for the timeout."""

    def __init__(self, name: str, fd: int, timeout: float, own: bool):
        self.name = name
        self.fd = fd
        self.timeout = timeout
        self.own = own
        try:
            self.regular = stat.S_ISREG(os.fstat(fd).st_mode)
        except OSError:
            self.regular = False

    def read(self) -> bytes:
        if not self.regular:
            r, _, _ = select.select([self.fd], [], [], self.timeout)
            if not r:
                return b""
        try:
            data = os.read(self.fd, 1 << 16)
        except OSError as e:
            raise EndOfStream(f"{self.name}: read failed ({e.strerror or e})") from None
        if not data:
            raise EndOfStream(f"{self.name}: end of input")
        return data

    def close(self) -> None:
        if self.own:
            os.close(self.fd)


def _is_url(spec: str) -> bool:
    return "://" in spec


def open_link(spec: str, baud: int = 921600, timeout: float = 0.05) -> Link:
    """Open what ``--port``/``--input`` names (see the module docstring)."""
    if spec == "-":
        return FdLink("stdin", sys.stdin.fileno(), timeout, own=False)
    if _is_url(spec):
        return SerialLink(spec, baud, timeout)
    try:
        st = os.stat(spec)
    except OSError as e:
        raise LinkError(f"cannot open {spec}: {e.strerror or e}") from None
    if stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode):
        try:
            fd = os.open(spec, os.O_RDONLY)
        except OSError as e:
            raise LinkError(f"cannot open {spec}: {e.strerror or e}") from None
        return FdLink(spec, fd, timeout, own=True)
    if stat.S_ISDIR(st.st_mode):
        raise LinkError(f"cannot open {spec}: it is a directory")
    return SerialLink(spec, baud, timeout)


def list_ports() -> list:
    """(device, description, hwid) for every serial port pyserial finds."""
    try:
        from serial.tools import list_ports as lp
    except ImportError:
        raise LinkError("pyserial is not installed (pip install pyserial)") from None
    return [(p.device, p.description, p.hwid) for p in sorted(lp.comports(), key=lambda p: p.device)]


def wrap_port(port, name: Optional[str] = None, timeout: float = 0.05) -> Link:
    """A Link over an already open pyserial port object (used by tests and by callers that own the port)."""
    return SerialLink(name or getattr(port, "name", None) or "port", 0, timeout, port=port)
