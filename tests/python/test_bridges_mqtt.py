# SPDX-License-Identifier: MIT
"""``orient log --mqtt``: end to end against a real mosquitto broker started here (127.0.0.1, a free port), with
mosquitto_sub as the subscriber; the broker goes away mid-log and comes back, and every row must arrive.

Needs the Debian packages mosquitto and mosquitto-clients (scripts/ci/bridges.sh installs them); skipped with the
reason otherwise. Every wait has a deadline; the log runs as a subprocess reading its frames from stdin."""
from __future__ import annotations

import getpass
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from orient import protocol as P
from orient.evalfiles import read_estimate
from orient.rotation import quat_from_rpy

MOSQUITTO = shutil.which("mosquitto") or next(
    (p for p in ("/usr/sbin/mosquitto", "/usr/local/sbin/mosquitto") if os.access(p, os.X_OK)), None)
MOSQUITTO_SUB = shutil.which("mosquitto_sub")
MOSQUITTO_PUB = shutil.which("mosquitto_pub")
needs_broker = pytest.mark.skipif(
    not (MOSQUITTO and MOSQUITTO_SUB and MOSQUITTO_PUB),
    reason="needs the mosquitto broker and mosquitto-clients (apt-get install mosquitto mosquitto-clients; "
           "scripts/ci/bridges.sh)")

TOPIC = "orient-test/board1"
ORIENT = [sys.executable, "-c", "import sys; from orient.cli import main; sys.exit(main())"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(cond, what, timeout=20.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


class Broker:
    """mosquitto on 127.0.0.1:port; persistence on, so that the subscriber's session outlives a restart."""

    def __init__(self, d, port):
        self.port = port
        (d / "db").mkdir()
        self.conf = d / "mosquitto.conf"
        # user: as root, mosquitto would switch to user mosquitto, who cannot write the test's folder
        self.conf.write_text(f"user {getpass.getuser()}\nlistener {port} 127.0.0.1\nallow_anonymous true\n"
                             "persistence true\n"
                             f"persistence_location {d / 'db'}/\nmax_queued_messages 0\n")
        self.log = open(d / "broker.log", "ab")
        self.proc = None

    def start(self):
        self.proc = subprocess.Popen([MOSQUITTO, "-c", str(self.conf)], stdout=self.log, stderr=subprocess.STDOUT)

        def up():
            assert self.proc.poll() is None, "mosquitto exited at start (see broker.log)"
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.2).close()
                return True
            except OSError:
                return False

        _wait(up, "mosquitto to listen")

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)  # saves the persistent sessions
            self.proc.wait(timeout=10)
        self.proc = None

    def close(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=10)
        self.log.close()


class Subscriber:
    """mosquitto_sub, QoS 1, persistent session (-c): it reconnects by itself and gets what it missed."""

    def __init__(self, d, port):
        self.path = d / "sub.txt"
        self.port = port
        self.out = open(self.path, "wb")
        self.proc = subprocess.Popen(
            ["stdbuf", "-oL", MOSQUITTO_SUB, "-h", "127.0.0.1", "-p", str(port), "-i", "orient-test-sub", "-c",
             "-q", "1", "-t", f"{TOPIC}/#", "-v"] if shutil.which("stdbuf") else
            [MOSQUITTO_SUB, "-h", "127.0.0.1", "-p", str(port), "-i", "orient-test-sub", "-c", "-q", "1",
             "-t", f"{TOPIC}/#", "-v"], stdout=self.out, stderr=subprocess.STDOUT)

    def messages(self):
        out = []
        for line in self.path.read_text(errors="replace").splitlines():
            topic, _, payload = line.partition(" ")
            if topic.startswith(TOPIC + "/") and payload.startswith("{"):
                try:
                    out.append((topic[len(TOPIC) + 1:], json.loads(payload)))
                except json.JSONDecodeError:
                    pass  # a line still being written
        return out

    def rows(self):
        return {m["seq"]: m for k, m in self.messages() if k == "row"}

    def ready(self):
        """Subscribed: a probe published now reaches it."""
        def got():
            subprocess.run([MOSQUITTO_PUB, "-h", "127.0.0.1", "-p", str(self.port), "-t", f"{TOPIC}/probe", "-q",
                            "1", "-m", '{"probe":1}'], check=True, timeout=10)
            time.sleep(0.1)
            return any(k == "probe" for k, _ in self.messages())

        _wait(got, "mosquitto_sub to subscribe")

    def close(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.out.close()


def _stream(n):
    enc = P.Encoder(0)
    chunks = []
    for i in range(n):
        t = 1_000_000 + 10_000 * i
        b = enc.sample(t, (0.01 * i, 0.02, -0.03), (0.1, 0.2, 9.81), (20.0, 1.0, -40.0) if i % 4 == 0 else None)
        b += enc.orientation(t, quat_from_rpy(np.array([0.3 * np.sin(i / 40), 0.2, 0.01 * i])), bias=(1e-3, 0, 0),
                             std=(0.01, 0.1), flags=0x11)
        if i % 100 == 0:
            b += enc.status(t, uptime_ms=t // 1000, sample_rate_hz=100.0)
        chunks.append(b)
    return chunks


def _csv_rows(path):
    lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    return max(0, len(lines) - 1)


@pytest.fixture
def broker(tmp_path):
    b = Broker(tmp_path, _free_port())
    b.start()
    yield b
    b.close()


@needs_broker
def test_rows_survive_the_broker_going_away_and_coming_back(tmp_path, broker):
    sub = Subscriber(tmp_path, broker.port)
    log = None
    try:
        sub.ready()
        chunks = _stream(250)
        out = tmp_path / "log.csv"
        log = subprocess.Popen(ORIENT + ["log", "--port", "-", "-o", str(out), "-q", "--mqtt",
                                         f"mqtt://127.0.0.1:{broker.port}/{TOPIC}", "--mqtt-wait", "20"],
                               stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        log.stdin.write(b"".join(chunks[:100]))
        log.stdin.flush()
        # The last instant of what was read waits for its partner frames, so 99 rows are complete.
        _wait(lambda: len(sub.rows()) >= 99, "the first 99 rows at the subscriber")
        broker.stop()
        log.stdin.write(b"".join(chunks[100:200]))
        log.stdin.flush()
        part = tmp_path / "log.csv.part"
        _wait(lambda: _csv_rows(part) >= 199, "orient log to take rows 100..199 while the broker is away")
        assert len(sub.rows()) < 199  # they did not reach anyone yet: they wait in the publisher's buffer
        broker.start()
        _wait(lambda: len(sub.rows()) >= 199, "the buffered rows once the broker is back", timeout=30)
        log.stdin.write(b"".join(chunks[200:]))
        log.stdin.close()
        rc = log.wait(timeout=60)
        err = log.stderr.read().decode()
        assert rc == 0, err
        assert "250 of 250 rows acknowledged" in err and "reconnected 1 times" in err, err
        _wait(lambda: len(sub.rows()) == 250 and any(
            k == "state" and m.get("state") == "stopped" for k, m in sub.messages()), "every row and the end state")
    finally:
        if log and log.poll() is None:
            log.kill()
            log.wait(timeout=10)
        sub.close()
    rows = sub.rows()
    est = read_estimate(str(out))
    c = est.columns
    assert len(est.t) == 250
    assert sorted(rows) == [int(s) for s in c["seq"]]
    for k, seq in enumerate(c["seq"]):
        m = rows[int(seq)]
        assert m["type"] == "row" and m["flags"] == 0x11 and m["mode"] == int(c["mode"][k])
        for col in ("t", "qw", "qx", "qy", "qz", "yaw", "gx", "ax", "az", "std_heading", "bias_gx"):
            assert np.isclose(m[col], c[col][k], rtol=1e-8, atol=1e-12), (col, k)
        if k % 4 == 0:
            assert np.allclose([m["mx"], m["my"], m["mz"]], [20, 1, -40], rtol=1e-6)
        else:
            assert m["mx"] is None and m["my"] is None  # not measured at this row: null, never 0
    status = [m for k, m in sub.messages() if k == "status"]
    assert sorted({m["uptime_ms"] for m in status}) == [1000, 2000, 3000]
    assert all(m["sample_rate_hz"] == 100.0 and m["type"] == "status" for m in status)
    stopped = [m for k, m in sub.messages() if k == "state" and m.get("state") == "stopped"]
    assert stopped


@needs_broker
def test_no_broker_rows_dropped_are_counted_and_exit_5(tmp_path):
    port = _free_port()  # nothing listens there
    chunks = _stream(200)
    out = tmp_path / "log.csv"
    r = subprocess.run(ORIENT + ["log", "--port", "-", "-o", str(out), "-q", "--mqtt",
                                 f"mqtt://127.0.0.1:{port}/{TOPIC}", "--mqtt-buffer", "50", "--mqtt-wait", "0.5"],
                       input=b"".join(chunks), capture_output=True, timeout=60)
    err = r.stderr.decode()
    assert r.returncode == 5, err  # the log file is complete, but rows did not reach the broker: data lost
    assert _csv_rows(out) == 200  # the file has every row regardless
    m = re.search(r"0 of 200 rows acknowledged.*dropped (\d+) rows and (\d+) status.*; (\d+) rows and (\d+) status "
                  r"messages not delivered", err)
    assert m, err
    dropped, undelivered = int(m.group(1)), int(m.group(3))
    assert dropped + undelivered == 200 and 0 < undelivered <= 50
    assert "never connected" in err


@pytest.mark.parametrize("url, why", [("http://127.0.0.1/x", "expected mqtt://"), ("mqtt://127.0.0.1", "no topic"),
                                      ("mqtt://127.0.0.1:1883/a/#", "wildcards"), ("mqtt://127.0.0.1:99999/a",
                                                                                   "bad port")])
def test_bad_mqtt_url_refused_before_logging(tmp_path, url, why):
    cap = tmp_path / "cap.bin"
    cap.write_bytes(b"".join(_stream(3)))
    out = tmp_path / "log.csv"
    r = subprocess.run(ORIENT + ["log", "-i", str(cap), "-o", str(out), "--mqtt", url], capture_output=True,
                       timeout=60)
    assert r.returncode == 1 and why in r.stderr.decode() and not out.exists()


@needs_broker
@pytest.mark.skipif(not shutil.which("mosquitto_passwd"), reason="needs mosquitto_passwd (package mosquitto)")
def test_user_and_password(tmp_path):
    port = _free_port()
    pw = tmp_path / "passwd"
    subprocess.run(["mosquitto_passwd", "-b", "-c", str(pw), "orient", "s3cret:x"], check=True, timeout=30)
    os.chmod(pw, 0o644)
    b = Broker(tmp_path, port)
    b.conf.write_text(b.conf.read_text().replace("allow_anonymous true", "allow_anonymous false") +
                      f"password_file {pw}\n")
    b.start()
    try:
        chunks = b"".join(_stream(20))
        ok = subprocess.run(ORIENT + ["log", "--port", "-", "-o", str(tmp_path / "a.csv"), "-q", "--mqtt",
                                      f"mqtt://orient:s3cret%3Ax@127.0.0.1:{port}/{TOPIC}"],
                            input=chunks, capture_output=True, timeout=60)
        assert ok.returncode == 0 and "20 of 20 rows acknowledged" in ok.stderr.decode(), ok.stderr.decode()
        bad = subprocess.run(ORIENT + ["log", "--port", "-", "-o", str(tmp_path / "b.csv"), "-q", "--mqtt",
                                       f"mqtt://orient:wrong@127.0.0.1:{port}/{TOPIC}"],
                             input=chunks, capture_output=True, timeout=60)
        err = bad.stderr.decode()
        assert bad.returncode == 5 and "refused the connection" in err and "0 of 20 rows" in err, err
    finally:
        b.close()
