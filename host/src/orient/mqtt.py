# SPDX-License-Identifier: MIT
"""``orient log --mqtt mqtt://HOST[:PORT]/TOPIC``: publish every logged row (and STATUS frame) to an MQTT broker.

A small MQTT 3.1.1 publisher of its own (no dependency): QoS 1 (at least once: the broker acknowledges each
message; a message sent but not acknowledged when the connection dies is sent again after the reconnect, so a
subscriber may see a row twice -- ``seq``/``t`` tell), clean session, keep-alive 30 s.

Topics and payloads (UTF-8 JSON, one object per message; docs/BRIDGES.md):

    TOPIC/row     every row orient log writes: {"type": "row", "t": ..., "host_time": ..., "seq": ..., "qw": ...}
                  with every column of orient.log by name (SI units, rad), null where the row has no value
    TOPIC/status  every STATUS frame: {"type": "status", "t", "host_time", "seq", "uptime_ms", "sample_rate_hz",
                  ..., "est_flags", "est_flag_names", "mode", "streaming", "fw_version"}
    TOPIC/state   retained: {"state": "online"|"offline"|"stopped", ...}; "offline" is the broker's last will
                  (the logger vanished), "stopped" comes with the end-of-log counts

Buffering: messages wait in a queue of at most ``max_buffer`` messages (sent and unacknowledged ones included)
while the broker is away; the publisher reconnects by itself (0.2 s, doubling to 5 s between tries). When the
queue is full the *oldest* waiting message is dropped (a monitor wants the newest) and counted. At the end the
publisher waits up to ``drain_s`` for the broker to acknowledge the rest; what is still unacknowledged then is
counted as undelivered. ``close()`` reports both; a log with any message lost exits non-zero (orient.log).
"""
from __future__ import annotations

import collections
import json
import os
import select
import socket
import struct
import sys
import threading
import time
from typing import Deque, Dict, List, Optional, Tuple
from urllib.parse import unquote, urlsplit

from orient import convert as C

DEFAULT_PORT = 1883
DEFAULT_BUFFER = 20000
KEEPALIVE_S = 30
WINDOW = 64  # messages in flight (sent, not yet acknowledged)


class MqttError(ValueError):
    """A bad ``--mqtt`` URL or a broker that refuses the connection for good."""


def parse_url(url: str) -> Tuple[str, int, str, Optional[str], Optional[str]]:
    """``mqtt://[USER[:PASSWORD]@]HOST[:PORT]/TOPIC`` -> (host, port, topic, user, password)."""
    u = urlsplit(url)
    if u.scheme != "mqtt":
        raise MqttError(f"--mqtt {url!r}: expected mqtt://HOST[:PORT]/TOPIC (mqtts/TLS is not supported)")
    try:
        port = u.port or DEFAULT_PORT
    except ValueError:
        raise MqttError(f"--mqtt {url!r}: bad port") from None
    host = u.hostname
    topic = unquote(u.path.lstrip("/")).rstrip("/")
    if not host:
        raise MqttError(f"--mqtt {url!r}: no host")
    if not topic:
        raise MqttError(f"--mqtt {url!r}: no topic (mqtt://HOST[:PORT]/TOPIC)")
    if u.query:
        raise MqttError(f"--mqtt {url!r}: no ?options are understood")
    if "+" in topic or "#" in topic or "\0" in topic or u.fragment or url.endswith("#"):
        raise MqttError(f"--mqtt {url!r}: a topic to publish to has no wildcards (+, #)")
    if len(topic.encode()) > 60000:
        raise MqttError(f"--mqtt {url!r}: topic too long")
    return host, port, topic, (unquote(u.username) if u.username else None), \
        (unquote(u.password) if u.password else None)


# ----------------------------------------------------------------------------------------------------------------
# MQTT 3.1.1 packets (OASIS standard, sections 2 and 3)

def _varlen(n: int) -> bytes:
    out = bytearray()
    while True:
        b, n = n % 128, n // 128
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)


def _str(s) -> bytes:
    b = s.encode("utf-8") if isinstance(s, str) else bytes(s)
    return struct.pack(">H", len(b)) + b


def _packet(kind: int, body: bytes) -> bytes:
    return bytes([kind]) + _varlen(len(body)) + body


def connect_packet(client_id: str, keepalive: int, will: Optional[Tuple[str, bytes]] = None,
                   user: Optional[str] = None, password: Optional[str] = None) -> bytes:
    flags = 0x02  # clean session
    payload = _str(client_id)
    if will:
        flags |= 0x04 | (1 << 3) | 0x20  # will, will QoS 1, will retain
        payload += _str(will[0]) + _str(will[1])
    if user is not None:
        flags |= 0x80
        payload += _str(user)
        if password is not None:
            flags |= 0x40
            payload += _str(password)
    return _packet(0x10, _str("MQTT") + bytes([4, flags]) + struct.pack(">H", keepalive) + payload)


def publish_packet(topic: str, payload: bytes, pid: int, qos: int = 1, retain: bool = False,
                   dup: bool = False) -> bytes:
    head = 0x30 | (0x08 if dup else 0) | (qos << 1) | (0x01 if retain else 0)
    body = _str(topic) + (struct.pack(">H", pid) if qos else b"") + payload
    return _packet(head, body)


CONNACK_ERRORS = {1: "unacceptable protocol version", 2: "client id rejected", 3: "server unavailable",
                  4: "bad user name or password", 5: "not authorized"}


class _Conn:
    """One TCP connection: whole packets in, whole packets out."""

    def __init__(self, host: str, port: int, timeout: float):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.buf = bytearray()

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def packets(self, timeout: float) -> List[Tuple[int, bytes]]:
        """Packets received within ``timeout`` (none is fine); raises OSError / EOFError when the link is gone."""
        r, _, _ = select.select([self.sock], [], [], timeout)
        if r:
            data = self.sock.recv(65536)
            if not data:
                raise EOFError("the broker closed the connection")
            self.buf += data
        out = []
        while len(self.buf) >= 2:
            n, mult, i = 0, 1, 1
            while True:
                if i >= len(self.buf):
                    return out
                b = self.buf[i]
                n += (b & 0x7F) * mult
                mult *= 128
                i += 1
                if not b & 0x80:
                    break
                if i > 4:
                    raise EOFError("malformed packet from the broker")
            if len(self.buf) < i + n:
                return out
            out.append((self.buf[0], bytes(self.buf[i:i + n])))
            del self.buf[:i + n]
        return out

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass


class Publisher:
    """Publishes queued messages from a background thread, reconnecting while the broker is away."""

    def __init__(self, url: str, max_buffer: int = DEFAULT_BUFFER, drain_s: float = 5.0,
                 client_id: Optional[str] = None, keepalive: int = KEEPALIVE_S, log=sys.stderr):
        self.host, self.port, self.topic, self.user, self.password = parse_url(url)
        if max_buffer < 1:
            raise MqttError("the MQTT buffer holds at least one message")
        self.url = url
        self.max_buffer = max_buffer
        self.drain_s = drain_s
        self.keepalive = keepalive
        self.client_id = client_id or f"orient-log-{socket.gethostname()[:20]}-{os.getpid()}"
        self.log = log
        self.queue: Deque[Tuple[str, bytes, bool, str]] = collections.deque()  # topic, payload, retain, kind
        self.inflight: "collections.OrderedDict[int, Tuple[str, bytes, bool, str]]" = collections.OrderedDict()
        self.lock = threading.Lock()
        self.wake = threading.Event()  # new messages to send
        self.stop_evt = threading.Event()  # close(): ends a reconnect wait at once
        self.stopping = False
        self.connected = False
        self.fatal: Optional[str] = None
        self.next_pid = 1
        self.queued: Dict[str, int] = collections.Counter()
        self.acked: Dict[str, int] = collections.Counter()
        self.dropped: Dict[str, int] = collections.Counter()
        self.connects = 0
        self.last_error: Optional[str] = None
        self.lost = 0
        self.rc: Optional[int] = None  # set by close(): 0 when every message reached the broker
        self.will = (f"{self.topic}/state", json.dumps({"state": "offline", "client": self.client_id}).encode())
        self.thread = threading.Thread(target=self._run, name="orient-mqtt", daemon=True)
        self.thread.start()

    # -- called by the logger ------------------------------------------------------------------------------------
    def publish(self, subtopic: str, obj: Dict, kind: str, retain: bool = False) -> None:
        payload = json.dumps(obj, allow_nan=False, separators=(",", ":")).encode()
        with self.lock:
            self.queued[kind] += 1
            while len(self.queue) + len(self.inflight) >= self.max_buffer and self.queue:
                old = self.queue.popleft()
                self.dropped[old[3]] += 1
            if len(self.queue) + len(self.inflight) >= self.max_buffer:  # all in flight: drop the new one
                self.dropped[kind] += 1
            else:
                self.queue.append((f"{self.topic}/{subtopic}", payload, retain, kind))
        self.wake.set()

    def write(self, block) -> None:
        """An orient.log sink: every row of the block (orient.log.RowBlock) as one message."""
        for r in C.block_rows(block):
            self.publish("row", C.row_payload(r), "row")

    def status(self, host_t: float, s) -> None:
        self.publish("status", C.status_payload(host_t, s), "status")

    def pending(self) -> int:
        with self.lock:
            return len(self.queue) + len(self.inflight)

    def close(self, summary: Optional[Dict] = None) -> int:
        """Wait up to drain_s for the rest to be acknowledged, then disconnect. Prints the counts; returns 0 when
        every message reached the broker, else 1. A second call returns the first one's result."""
        if self.rc is not None:
            return self.rc
        state = {"state": "stopped", "client": self.client_id}
        state.update(summary or {})
        if self.pending() < self.max_buffer:  # never at the cost of a waiting row
            self.publish("state", state, "state", retain=True)
        deadline = time.monotonic() + self.drain_s
        try:
            while self.pending() and time.monotonic() < deadline and not self.fatal:
                time.sleep(0.02)
        except KeyboardInterrupt:  # a second Ctrl-C: stop waiting, count what is left
            pass
        self.stopping = True
        self.stop_evt.set()
        self.wake.set()
        self.thread.join(timeout=5.0)
        with self.lock:
            undelivered: Dict[str, int] = collections.Counter()
            for m in list(self.queue) + list(self.inflight.values()):
                undelivered[m[3]] += 1
        rows_lost = self.dropped["row"] + undelivered["row"]
        msg = (f"orient log: MQTT {self.host}:{self.port} topic {self.topic}/row: {self.acked['row']} of "
               f"{self.queued['row']} rows acknowledged by the broker, {self.acked['status']} status messages")
        if self.dropped["row"] or self.dropped["status"]:
            msg += (f"; dropped {self.dropped['row']} rows and {self.dropped['status']} status messages (buffer "
                    f"of {self.max_buffer} full while the broker was away)")
        if undelivered["row"] or undelivered["status"]:
            msg += (f"; {undelivered['row']} rows and {undelivered['status']} status messages not delivered "
                    f"within {self.drain_s:g} s at the end")
        if self.connects > 1:
            msg += f"; reconnected {self.connects - 1} times"
        if self.fatal:
            msg += f"; {self.fatal}"
        elif self.connects == 0 and self.last_error:
            msg += f"; never connected: {self.last_error}"
        print(msg, file=self.log)
        self.lost = rows_lost + self.dropped["status"] + undelivered["status"]
        self.rc = 1 if self.lost or self.fatal else 0
        return self.rc

    # -- the connection thread -----------------------------------------------------------------------------------
    def _run(self) -> None:
        backoff = 0.2
        while not self.stopping:
            try:
                conn = self._connect()
            except (OSError, EOFError) as e:
                self.last_error = str(e) or type(e).__name__
                self.stop_evt.wait(backoff)
                backoff = min(backoff * 2, 5.0)
                continue
            except MqttError as e:
                self.fatal = str(e)
                return
            backoff = 0.2
            try:
                self._serve(conn)
            except (OSError, EOFError) as e:
                self.last_error = str(e) or type(e).__name__
            finally:
                self.connected = False
                conn.close()
                with self.lock:  # unacknowledged messages go first again, in their order
                    self.queue.extendleft(reversed(list(self.inflight.values())))
                    self.inflight.clear()

    def _connect(self) -> _Conn:
        conn = _Conn(self.host, self.port, timeout=2.0)
        try:
            conn.send(connect_packet(self.client_id, self.keepalive, self.will, self.user, self.password))
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                for kind, body in conn.packets(0.1):
                    if kind >> 4 == 2 and len(body) == 2:
                        if body[1]:
                            raise MqttError(f"the broker refused the connection: "
                                            f"{CONNACK_ERRORS.get(body[1], f'code {body[1]}')}")
                        self.connected = True
                        self.connects += 1
                        conn.sock.settimeout(10.0)
                        online = json.dumps({"state": "online", "client": self.client_id}).encode()
                        conn.send(publish_packet(f"{self.topic}/state", online, 0, qos=0, retain=True))
                        return conn
                    raise EOFError(f"unexpected packet 0x{kind:02x} before CONNACK")
            raise EOFError("no CONNACK from the broker within 5 s")
        except BaseException:
            conn.close()
            raise

    def _serve(self, conn: _Conn) -> None:
        last_sent = time.monotonic()
        ping_sent: Optional[float] = None
        while True:
            batch = []
            with self.lock:
                while self.queue and len(self.inflight) < WINDOW:
                    m = self.queue.popleft()
                    pid = self.next_pid
                    self.next_pid = pid % 65535 + 1
                    self.inflight[pid] = m
                    batch.append(publish_packet(m[0], m[1], pid, retain=m[2]))
            if batch:
                conn.send(b"".join(batch))
                last_sent = time.monotonic()
            elif self.stopping:
                conn.send(_packet(0xE0, b""))  # DISCONNECT: a clean end, no last will
                return
            for kind, body in conn.packets(0.0 if batch else 0.05):
                if kind >> 4 == 4 and len(body) == 2:  # PUBACK
                    pid = struct.unpack(">H", body)[0]
                    with self.lock:
                        m = self.inflight.pop(pid, None)
                        if m is not None:
                            self.acked[m[3]] += 1
                elif kind >> 4 == 13:  # PINGRESP
                    ping_sent = None
            now = time.monotonic()
            if ping_sent is not None and now - ping_sent > self.keepalive:
                raise EOFError("no PINGRESP from the broker")
            if ping_sent is None and now - last_sent > self.keepalive / 2:
                conn.send(_packet(0xC0, b""))
                ping_sent = last_sent = now
            if not batch and not self.inflight and not self.stopping:
                self.wake.wait(0.05)
                self.wake.clear()
