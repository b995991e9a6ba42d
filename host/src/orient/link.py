# SPDX-License-Identifier: MIT
"""Byte transports for the host tool: a serial port, a pyserial URL, a captured file or stdin.

``open_link(spec)`` takes what a user types after ``--port``:
- a serial device (``/dev/ttyUSB0``, ``COM3``, a pty slave such as ``/dev/pts/5``),
- a pyserial URL (``loop://``, ``socket://host:port``, ``rfc2217://...``; see pyserial's ``serial_for_url``),
- ``-`` for stdin, or the path of a regular file holding a captured byte stream (read once, then end of stream).
pyserial is imported only when a port or URL is opened, so offline commands work without it.

A serial device is opened for this process alone: an advisory ``flock`` (pyserial's ``exclusive=True``, which every
``orient`` command takes) and ``TIOCEXCL`` (the kernel then refuses other opens, root's aside); a port another
process holds is refused with one line, ``port busy: PID N (command) holds it``. Opening does not flush what the
port has buffered already, so nothing the device sent just before is lost. Permission problems say what to do.

Exit codes shared by ``listen``, ``log``, ``plot --port`` and ``record`` (docs/HOST.md): EXIT_* below.
"""
from __future__ import annotations

import errno
import os
import re
import select
import stat
import sys
from typing import Optional

# Exit codes (docs/HOST.md). 0 only when the requested duration, count or input was read in full.
EXIT_OK = 0
EXIT_ERROR = 1          # could not start or could not write (a bad port, file, option value; disk full)
EXIT_USAGE = 2          # bad command line (argparse) or a request that cannot be done here (no display)
EXIT_CUT_SHORT = 4      # the stream ended before the requested duration/count: the port went away, read error,
                        # interrupted (Ctrl-C, SIGTERM) before a requested --duration/--count
EXIT_DATA_LOST = 5      # the whole duration was read, but frames were lost on the way (sequence gaps) or rows
                        # could not be written in time order
EXIT_BUSY = 6           # the port is held by another process
EXIT_RESTART = 7        # the device restarted and --on-restart stop was given
EXIT_NOT_PROTOCOL = 8   # bytes arrived but no valid frame: not the Orient binary protocol (text mode, wrong baud)
EXIT_CODES = {EXIT_OK: "complete", EXIT_ERROR: "error", EXIT_USAGE: "usage", EXIT_CUT_SHORT: "cut short",
              EXIT_DATA_LOST: "data lost", EXIT_BUSY: "port busy", EXIT_RESTART: "device restarted",
              EXIT_NOT_PROTOCOL: "not the Orient protocol"}

# Bytes without a single valid frame after which a stream is diagnosed as not the binary protocol.
NOT_PROTOCOL_BYTES = 4096


class EndOfStream(Exception):
    """The stream ended: end of file, or the port went away (cable pulled, pty closed). The message says which."""


class LinkError(Exception):
    """The link could not be opened or used; the message names it and says why."""

    code = EXIT_ERROR


class PortBusy(LinkError):
    """Another process holds the port."""

    code = EXIT_BUSY


def announces_end(text: str) -> bool:
    """True for a device TEXT line that announces the end of its stream (orientd: "trace X ended: ..."), after
    which the port closing is the planned end, not a cut."""
    return bool(re.match(r"trace .* ended\b", text))


def permission_hint(path: str) -> str:
    """What to do about EACCES on a device node, by its kind."""
    base = os.path.basename(os.path.realpath(path)) if os.path.exists(path) else os.path.basename(path)
    if base.startswith("i2c-"):
        return ("the I2C bus needs group access: add yourself to the i2c group (sudo usermod -aG i2c $USER, then "
                "log in again) or install the udev rule that grants it")
    if base.startswith("gpiochip"):
        return ("the GPIO chip needs group access: add yourself to the gpio group (sudo usermod -aG gpio $USER, "
                "then log in again) or install the udev rule that grants it")
    return ("serial ports belong to the dialout group: sudo usermod -aG dialout $USER, then log in again "
            "(or run from a session that has the group)")


def missing_hint(path: str) -> str:
    base = os.path.basename(path)
    if base.startswith("i2c-"):
        return ("no such I2C bus: enable I2C (Raspberry Pi: raspi-config, or dtparam=i2c_arm=on in config.txt) and "
                "load the device driver (sudo modprobe i2c-dev); i2cdetect -l lists the buses")
    if base.startswith("gpiochip"):
        return "no such GPIO chip: gpiodetect lists the chips"
    return "no such port: orient ports lists the serial ports"


def os_error_text(path: str, e: OSError) -> str:
    """An OSError on a device path as one line that says what to do."""
    what = e.strerror or str(e)
    if e.errno in (errno.EACCES, errno.EPERM):
        return f"{path}: permission denied; {permission_hint(path)}"
    if e.errno == errno.ENOENT:
        return f"{path}: {what}; {missing_hint(path)}"
    return f"{path}: {what}"


def _proc_name(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
    except OSError:
        return "?"
    if not argv:
        return "?"
    # "python3 -m orient.cli log ..." / ".venv/bin/orient log ...": name the program and its first words.
    words = [os.path.basename(argv[0])] + argv[1:4]
    return " ".join(words)


def _pts_index(path: str) -> Optional[int]:
    real = os.path.realpath(path)
    m = re.fullmatch(r"/dev/pts/(\d+)", real)
    return int(m.group(1)) if m else None


def _holds_master(pid: int, index: int) -> bool:
    """True when `pid` holds the master side of pty `index` (the device end, e.g. orientd --port pty)."""
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return False
    for fd in fds:
        try:
            if os.readlink(f"/proc/{pid}/fd/{fd}") not in ("/dev/ptmx", "/dev/pts/ptmx"):
                continue
            with open(f"/proc/{pid}/fdinfo/{fd}") as f:
                for line in f:
                    if line.startswith("tty-index:") and int(line.split()[1]) == index:
                        return True
        except (OSError, ValueError, IndexError):
            continue
    return False


def holders(path: str, lockers_only: bool = False) -> list:
    """PIDs of other processes that hold the device node `path`: the flock holders (from /proc/locks) first, then
    (unless lockers_only) the others that have it open (from /proc/*/fd), leaving out the process at the master
    end of a pty (the device itself). Empty when /proc tells nothing (another OS, no permission)."""
    try:
        st = os.stat(path)
    except OSError:
        return []
    me = os.getpid()
    out = []
    try:
        with open("/proc/locks") as f:
            dev = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
            for line in f:
                parts = line.split()
                if len(parts) >= 6 and parts[1] == "FLOCK" and parts[5] == dev and parts[4].isdigit():
                    pid = int(parts[4])
                    if pid != me and pid not in out:
                        out.append(pid)
    except OSError:
        pass
    if lockers_only and out:
        return out
    want = st.st_rdev if stat.S_ISCHR(st.st_mode) else None
    pts = _pts_index(path)
    try:
        pids = [int(p) for p in os.listdir("/proc") if p.isdigit()]
    except OSError:
        pids = []
    for pid in pids:
        if pid == me or pid in out:
            continue
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                s2 = os.stat(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            same = (s2.st_rdev == want and stat.S_ISCHR(s2.st_mode)) if want is not None else \
                (s2.st_ino == st.st_ino and s2.st_dev == st.st_dev)
            if same:
                if pts is None or not _holds_master(pid, pts):
                    out.append(pid)
                break
    return out


def busy_text(path: str) -> str:
    pids = holders(path, lockers_only=True)
    if not pids:
        return f"port busy: {path} is held by another process (could not tell which)"
    who = ", ".join(f"PID {p} ({_proc_name(p)})" for p in pids[:3])
    return f"port busy: {who} holds {path}"


class Link:
    """read() returns the bytes available within ``timeout`` seconds (b'' if none); raises EndOfStream at the end."""

    name = ""
    writable = False
    kind = "input"  # "input": its end is the end of what was to be read; "port": its end is a cut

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
    kind = "port"  # its end is the port going away: a cut, unless the device announced it

    def __init__(self, spec: str, baud: int, timeout: float, port=None):
        self.name = spec
        self.timeout = timeout
        self.fd: Optional[int] = None
        self.excl = False
        if port is not None:  # an already open pyserial object (tests inject loop:// ports this way)
            self.port = port
            return
        try:
            import serial  # lazy: pyserial is needed only for ports
        except ImportError:
            raise LinkError(f"{spec}: pyserial is not installed (pip install pyserial)") from None

        url = _is_url(spec)
        try:
            port = serial.serial_for_url(spec, baudrate=baud, timeout=timeout, exclusive=None if url else True,
                                         do_not_open=True)
            if not url:
                # pyserial flushes the input at open; what the device sent just before is the log's too.
                port._reset_input_buffer = lambda: None
            port.open()
        except serial.SerialException as e:
            en = getattr(e, "errno", None)
            if en in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EBUSY):
                raise PortBusy(busy_text(spec)) from None
            if en is not None and isinstance(en, int):
                raise LinkError(f"cannot open {os_error_text(spec, OSError(en, os.strerror(en)))}") from None
            raise LinkError(f"cannot open {spec}: {e}") from None
        except (ValueError, OSError) as e:
            if isinstance(e, OSError) and e.errno is not None:
                raise LinkError(f"cannot open {os_error_text(spec, e)}") from None
            raise LinkError(f"cannot open {spec}: {e}") from None
        self.port = port
        fd = getattr(port, "fd", None)
        if isinstance(fd, int):
            self.fd = fd
            try:
                import fcntl
                import termios

                fcntl.ioctl(fd, termios.TIOCEXCL)
                self.excl = True
            except (OSError, AttributeError, ImportError):
                pass  # not a tty (a socket URL), or no TIOCEXCL here: the flock still keeps orient out
            others = holders(spec)
            if others:
                # Root may open a TIOCEXCL port anyway, and a program that takes no lock is not kept out by
                # flock: say who else has it, since bytes it reads are lost to this log.
                who = ", ".join(f"PID {p} ({_proc_name(p)})" for p in others[:3])
                print(f"orient: warning: {spec} is also open in {who}; bytes it reads are lost here",
                      file=sys.stderr)

    def read(self) -> bytes:
        if self.fd is not None:
            return self._read_fd()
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

    def _read_fd(self) -> bytes:
        """A device node: select + os.read, what is there up to 256 KiB per call (cheaper than pyserial's
        byte-count reads at megabytes per second)."""
        fd = self.fd
        try:
            r, _, _ = select.select([fd], [], [], self.timeout)
        except (OSError, ValueError) as e:
            raise EndOfStream(f"{self.name}: the port was closed ({e})") from None
        if not r:
            return b""
        try:
            data = os.read(fd, 1 << 18)
        except BlockingIOError:
            return b""
        except OSError as e:
            if e.errno == errno.EIO:
                raise EndOfStream(f"{self.name}: the port went away (hang-up: device unplugged or closed)") from None
            raise EndOfStream(f"{self.name}: read failed ({e.strerror or e})") from None
        if not data:
            raise EndOfStream(f"{self.name}: the port went away (end of file on the device)")
        return data

    def write(self, data: bytes) -> None:
        import serial

        try:
            self.port.write(data)
            self.port.flush()
        except (serial.SerialException, OSError) as e:
            raise LinkError(f"{self.name}: write failed ({e})") from None

    def close(self) -> None:
        if self.excl and self.fd is not None:
            try:
                import fcntl
                import termios

                fcntl.ioctl(self.fd, termios.TIOCNXCL)  # the device side may hold the tty open after us
            except OSError:
                pass
            self.excl = False
        try:
            self.port.close()
        except Exception:  # closing a port that already went away must not mask the real error
            pass
        self.fd = None


class FdLink(Link):
    """A file (read to its end) or stdin / a pipe (read until EOF), with select() for the timeout."""

    kind = "input"  # its end (end of file) is the input read in full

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
            data = os.read(self.fd, 1 << 18)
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
        if spec.startswith("/dev/"):
            raise LinkError(f"cannot open {os_error_text(spec, e)}") from None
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
