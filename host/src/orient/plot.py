# SPDX-License-Identifier: MIT
"""``orient plot``: quaternion components, Euler angles and a 3-D view of the body axes, offline or live.

Offline (``orient plot FILE.csv -o out.png|svg``) reads any estimate file (orient.evalfiles: an ``orient log``, an
``orientd --replay`` output, a trace with truth). Live (``orient plot --port P``) decodes in a reader thread into a
ring buffer and redraws at screen rate with blitting, so 1 kHz input never backs up; the plot shows the last
``--window`` seconds against time relative to now (static axes, which is what makes blitting possible). Without a
display (or with ``-o``) matplotlib's Agg backend is used and the figure is written to the file.
"""
from __future__ import annotations

import os
import sys
import threading
import time
from typing import Optional

import numpy as np

FIG_SIZE_IN = (12.0, 8.0)
DPI = 100


def _mpl(headless: bool):
    import matplotlib

    if headless:
        matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


IMAGE_SUFFIXES = (".png", ".svg", ".pdf")
NON_INTERACTIVE = ("agg", "cairo", "pdf", "pgf", "ps", "svg", "template")


class OutputProblem(Exception):
    """An image path that cannot be written, or no way to show a window; the message says why."""


def check_image_output(path: str) -> None:
    """Refuse, before any work, an -o that is a directory or names no image file (``DIR/`` would otherwise become a
    hidden ``DIR/.png``)."""
    base = os.path.basename(path)
    if not base or path.endswith(os.sep) or os.path.isdir(path):
        raise OutputProblem(f"-o {path}: is a directory; give an image file, e.g. {os.path.join(path, 'plot.png')}")
    stem, ext = os.path.splitext(base)
    if base.startswith(".") and not ext:
        stem, ext = "", base  # ".png": splitext sees a hidden file without suffix
    if ext.lower() not in IMAGE_SUFFIXES:
        raise OutputProblem(f"-o {path}: the name must end in {', '.join(IMAGE_SUFFIXES)}")
    if not stem:
        raise OutputProblem(f"-o {path}: names no file, only the suffix {ext}")
    d = os.path.dirname(path) or "."
    if not os.path.isdir(d):
        raise OutputProblem(f"-o {path}: directory {d} does not exist")


def interactive_problem() -> Optional[str]:
    """None if a window can be shown; else why not (no display, or matplotlib has no interactive backend)."""
    if _headless():
        return "no display (DISPLAY/WAYLAND_DISPLAY unset); give -o FILE.png|svg"
    import matplotlib
    import matplotlib.pyplot  # noqa: F401  (picks the backend)

    backend = str(matplotlib.get_backend()).lower()
    if backend.split(".")[-1].replace("module://", "") in NON_INTERACTIVE or "inline" in backend:
        return (f"matplotlib has no interactive backend here (it chose {backend}): install one (Debian: sudo apt "
                f"install python3-tk; or pip install PyQt5) or give -o FILE.png|svg")
    return None


def _headless() -> bool:
    return not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY") and sys.platform != "darwin" \
        and sys.platform != "win32"


def _rpy(q: np.ndarray, block: int = 1 << 16) -> np.ndarray:
    from orient.rotation import quat_to_rpy

    out = np.full((len(q), 3), np.nan)
    for k in range(0, len(q), block):  # in blocks: the conversion's temporaries stay small for a long log
        qb = q[k:k + block]
        ok = np.isfinite(qb).all(axis=1)
        if ok.any():
            out[k:k + block][ok] = quat_to_rpy(qb[ok])
    return out


PLOT_POINTS = 4000
"""Lines of more samples than twice this are drawn as their min/max envelope over this many buckets: more points
than the axes have pixels cost memory and time (1 h at 1 kHz is 3.6 M samples) and change nothing visible."""


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = PLOT_POINTS) -> tuple:
    """(t, y) reduced for drawing: per bucket of consecutive samples its minimum and maximum (NaN ignored; each
    column of an (N, k) y on its own), so spikes stay visible. Short inputs are returned as they are."""
    n = len(t)
    if n <= 2 * max_points:
        return t, y
    b = -(-n // max_points)
    nb = n // b
    m = nb * b
    yy = y[:m].reshape((nb, b) + y.shape[1:])
    tt = np.asarray(t[:m]).reshape(nb, b)
    out_t = np.empty(2 * nb + (n - m))
    out_y = np.empty((2 * nb + (n - m),) + y.shape[1:])
    out_t[0:2 * nb:2], out_t[1:2 * nb:2] = tt[:, 0], tt[:, -1]
    out_y[0:2 * nb:2] = np.fmin.reduce(yy, axis=1)
    out_y[1:2 * nb:2] = np.fmax.reduce(yy, axis=1)
    out_t[2 * nb:], out_y[2 * nb:] = t[m:], y[m:]
    return out_t, out_y


def _axes_tips(q: np.ndarray) -> np.ndarray:
    """Body x, y, z axes in the world frame: (N, 3 axes, 3 coords)."""
    from orient.rotation import mat_from_quat

    return np.swapaxes(mat_from_quat(q), -1, -2)  # columns of R are the body axes in world coordinates


def _break_wraps(t: np.ndarray, deg: np.ndarray) -> tuple:
    """(t, deg) with a NaN point inserted wherever an angle jumps by more than 180 deg (the +-180 wrap), so that a
    line is broken there instead of drawn straight across the plot."""
    jumps = np.flatnonzero(np.abs(np.diff(deg)) > 180.0) + 1
    if len(jumps) == 0:
        return t, deg
    return np.insert(np.asarray(t, dtype=float), jumps, np.nan), np.insert(np.asarray(deg, dtype=float), jumps, np.nan)


def figure_for(t: np.ndarray, q: np.ndarray, rpy: Optional[np.ndarray] = None, title: str = "",
               size_px: tuple = (1200, 800)):
    """A figure with quaternion components, Euler angles (deg) and the body axes in 3-D."""
    plt = _mpl(_headless())
    fig = plt.figure(figsize=(size_px[0] / DPI, size_px[1] / DPI), dpi=DPI)
    if rpy is None:
        rpy = _rpy(q)
    ok = np.isfinite(q).all(axis=1)
    tq, qq, rr = (t, q, rpy) if ok.all() else (t[ok], q[ok], rpy[ok])
    q_all = qq
    rr = envelope(tq, rr)[1]
    tq, qq = envelope(tq, qq)
    ax_q = fig.add_subplot(2, 2, 1)
    for k, (name, col) in enumerate(zip("wxyz", ("k", "r", "g", "b"))):
        ax_q.plot(tq, qq[:, k], col, lw=1, label=f"q{name}")
    ax_q.set_ylim(-1.05, 1.05)
    ax_q.set_xlabel("t (s)")
    ax_q.set_title("quaternion (body→world ENU)")
    ax_q.legend(loc="upper right", fontsize=8, ncol=4)
    ax_q.grid(alpha=0.3)
    ax_e = fig.add_subplot(2, 2, 3)
    for k, (name, col) in enumerate(zip(("roll", "pitch", "yaw"), ("r", "g", "b"))):
        ax_e.plot(*_break_wraps(tq, np.degrees(rr[:, k])), col, lw=1, label=name)
    ax_e.set_ylim(-185, 185)
    ax_e.set_xlabel("t (s)")
    ax_e.set_ylabel("deg")
    ax_e.set_title("Euler angles (R = Rz(yaw) Ry(pitch) Rx(roll))")
    ax_e.legend(loc="upper right", fontsize=8, ncol=3)
    ax_e.grid(alpha=0.3)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    _draw_axes3d(ax3, q_all)
    if title:
        fig.suptitle(title)
    fig.subplots_adjust(left=0.06, right=0.95, bottom=0.07, top=0.92, wspace=0.15, hspace=0.35)
    return fig


def _draw_axes3d(ax3, q: np.ndarray) -> list:
    """Body axes at the last sample (thick) and the paths their tips traced (thin). Returns the axis lines."""
    cols = ("r", "g", "b")
    lines = []
    if len(q):
        step = max(1, len(q) // 2000)
        tips = _axes_tips(q[::step])  # subsampled first: no (N, 3, 3) temporary for a long log
        for k in range(3):
            ax3.plot(tips[:, k, 0], tips[:, k, 1], tips[:, k, 2], cols[k], lw=0.5, alpha=0.4)
        last = _axes_tips(q[-1:])[0]
    else:
        last = np.eye(3)
    for k, name in enumerate("xyz"):
        (ln,) = ax3.plot([0, last[k, 0]], [0, last[k, 1]], [0, last[k, 2]], cols[k], lw=3, label=f"body {name}")
        lines.append(ln)
    ax3.set_xlim(-1, 1)
    ax3.set_ylim(-1, 1)
    ax3.set_zlim(-1, 1)
    ax3.set_box_aspect((1, 1, 1))
    ax3.set_xlabel("east")
    ax3.set_ylabel("north")
    ax3.set_zlabel("up")
    ax3.set_title("body axes in ENU (tip paths thin)")
    ax3.legend(loc="upper left", fontsize=8)
    return lines


def save(fig, path: str) -> None:
    fig.savefig(path, dpi=DPI)
    import matplotlib.pyplot as plt

    plt.close(fig)


def run_plot_file(path: str, out: Optional[str], size_px: tuple = (1200, 800), quiet: bool = False) -> int:
    from orient.progress import file_bar
    from orient.trace import TraceError, read_log

    try:
        if out is not None:
            check_image_output(out)
        else:
            why = interactive_problem()
            if why:
                print(f"orient plot: {why}", file=sys.stderr)
                return 2
    except OutputProblem as e:
        print(f"orient plot: {e}", file=sys.stderr)
        return 1
    try:
        with file_bar(path, "reading", quiet=quiet) as bar:
            est = read_log(path, columns=("roll", "pitch", "yaw"), progress=bar.update_to)
    except TraceError as e:
        print(f"orient plot: {e}", file=sys.stderr)
        return 1
    rpy = est.rpy
    if not np.isfinite(est.q).all(axis=1).any():
        print(f"orient plot: {path}: no row holds a quaternion", file=sys.stderr)
        return 1
    fig = figure_for(est.t, est.q, rpy, title=os.path.basename(path), size_px=size_px)
    if out is None:
        import matplotlib.pyplot as plt

        plt.show()
        return 0
    try:
        save(fig, out)
    except (OSError, ValueError) as e:
        print(f"orient plot: cannot write {out}: {e}", file=sys.stderr)
        return 1
    print(f"orient plot: wrote {out}", file=sys.stderr)
    return 0


def plot_errors(r, out: str, title: str = "", size_px: tuple = (1200, 600)) -> None:
    """Error over time (total, heading, inclination, deg) of an orient.evalfiles.EvalResult."""
    plt = _mpl(True)
    fig = plt.figure(figsize=(size_px[0] / DPI, size_px[1] / DPI), dpi=DPI)
    ax = fig.add_subplot(1, 1, 1)
    e = r.errors
    s = r.scores
    for y, col, label in ((e.total, "k", f"total (RMSE {s.total_deg:.2f}°)"),
                          (e.heading, "b", f"heading (RMSE {s.heading_deg:.2f}°)"),
                          (e.inclination, "r", f"inclination (RMSE {s.inclination_deg:.2f}°)")):
        te, ye = envelope(r.t, y)
        ax.plot(te, np.degrees(ye), col, lw=1, label=label)
    ax.set_xlabel("trace t (s)")
    ax.set_ylabel("error (deg)")
    ax.set_title(title or "orientation error (BROAD definitions)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.1, top=0.92)
    save(fig, out)


class RingBuffer:
    """Fixed-size buffer of (t, q, rpy) filled by the reader thread, read by the drawing thread."""

    def __init__(self, n: int):
        self.t = np.full(n, np.nan)
        self.q = np.full((n, 4), np.nan)
        self.rpy = np.full((n, 3), np.nan)
        self.n = n
        self.i = 0
        self.count = 0
        self.lock = threading.Lock()

    def add(self, t: float, q, rpy) -> None:
        with self.lock:
            k = self.i
            self.t[k] = t
            self.q[k] = q
            self.rpy[k] = rpy
            self.i = (k + 1) % self.n
            self.count += 1

    def snapshot(self):
        with self.lock:
            idx = (np.arange(self.n) + self.i) % self.n
            return self.t[idx].copy(), self.q[idx].copy(), self.rpy[idx].copy(), self.count


class LivePlot:
    """Reader thread + blitted matplotlib animation over a Session."""

    def __init__(self, link, window: float = 10.0, max_rate: float = 2000.0):
        from orient.session import Session

        self.session = Session(link)
        self.window = window
        self.buf = RingBuffer(int(window * max_rate))
        self.stop = threading.Event()
        self.end_reason = ""
        self.cut = False
        self.announced = False
        self.invalid = 0
        self.thread = threading.Thread(target=self._reader, name="orient-plot-reader", daemon=True)

    def _reader(self) -> None:
        from orient.link import EndOfStream, announces_end
        from orient.protocol import Orientation, Text
        from orient.rotation import quat_to_rpy

        while not self.stop.is_set():
            try:
                got = self.session.poll()
            except EndOfStream as e:
                self.end_reason = str(e)
                self.cut = getattr(self.session.link, "kind", "input") == "port" and not self.announced
                break
            for _, m in got:
                if isinstance(m, Orientation):
                    q = np.asarray(m.q, dtype=float)
                    if not (np.isfinite(q).all() and abs(np.linalg.norm(q) - 1.0) <= 1e-3):
                        self.invalid += 1  # never drawn as a made-up attitude
                        continue
                    rpy = m.euler if m.euler is not None else quat_to_rpy(q)
                    self.buf.add(m.t, m.q, rpy)
                elif isinstance(m, Text) and announces_end(m.text):
                    self.announced = True
        self.stop.set()

    def exit_code(self, duration: Optional[float]) -> int:
        """orient.link EXIT_*: cut short when a port ended before the requested duration, data lost on gaps."""
        from orient.link import EXIT_CUT_SHORT, EXIT_DATA_LOST, EXIT_OK

        if self.cut and duration is not None:
            print(f"orient plot: cut short ({self.end_reason}) before the requested {duration:g} s", file=sys.stderr)
            return EXIT_CUT_SHORT
        c = self.session.decoder.counters
        if c.dropped_frames:
            print(f"orient plot: data lost: {c.dropped_frames} frames missing by sequence number", file=sys.stderr)
            return EXIT_DATA_LOST
        return EXIT_OK

    def build(self, size_px: tuple = (1200, 800)):
        plt = _mpl(_headless())
        self.fig = fig = plt.figure(figsize=(size_px[0] / DPI, size_px[1] / DPI), dpi=DPI)
        ax_q = fig.add_subplot(2, 2, 1)
        ax_e = fig.add_subplot(2, 2, 3)
        ax3 = fig.add_subplot(1, 2, 2, projection="3d")
        self.q_lines = [ax_q.plot([], [], c, lw=1, animated=True, label=f"q{n}")[0]
                        for n, c in zip("wxyz", ("k", "r", "g", "b"))]
        self.e_lines = [ax_e.plot([], [], c, lw=1, animated=True, label=n)[0]
                        for n, c in zip(("roll", "pitch", "yaw"), ("r", "g", "b"))]
        for ax, lim, title in ((ax_q, 1.05, "quaternion"), (ax_e, 185, "Euler angles (deg)")):
            ax.set_xlim(-self.window, 0)
            ax.set_ylim(-lim, lim)
            ax.set_xlabel("t - now (s)")
            ax.set_title(title)
            ax.grid(alpha=0.3)
            ax.legend(loc="upper left", fontsize=8, ncol=4)
        self.axis_lines = _draw_axes3d(ax3, np.zeros((0, 4)))
        for ln in self.axis_lines:
            ln.set_animated(True)
        self._title_t = 0.0
        fig.subplots_adjust(left=0.06, right=0.98, bottom=0.07, top=0.9, wspace=0.15, hspace=0.35)
        return fig

    def artists(self) -> list:
        return self.q_lines + self.e_lines + self.axis_lines

    def update(self, _frame=None) -> list:
        t, q, rpy, count = self.buf.snapshot()
        ok = np.isfinite(t)
        if ok.any():
            idx = np.flatnonzero(ok)
            last = idx[-1]
            # At most ~2000 points per line: more than the axes have pixels, and the redraw cost grows with them.
            idx = idx[::-1][::max(1, len(idx) // 2000)][::-1]
            tn = t[idx] - t[last]
            for k, ln in enumerate(self.q_lines):
                ln.set_data(tn, q[idx, k])
            for k, ln in enumerate(self.e_lines):
                ln.set_data(*_break_wraps(tn, np.degrees(rpy[idx, k])))
            tips = _axes_tips(q[last:last + 1])[0]
            for k, ln in enumerate(self.axis_lines):
                ln.set_data_3d([0, tips[k, 0]], [0, tips[k, 1]], [0, tips[k, 2]])
        now = time.monotonic()
        if now - self._title_t >= 1.0:
            # The status line goes to the window title once a second: text is the costliest thing to blit.
            self._title_t = now
            self.status = self.session.status_line().strip()
            manager = getattr(self.fig.canvas, "manager", None)
            if manager is not None:
                manager.set_window_title(f"orient plot {self.session.link.name}: {self.status}")
        return self.artists()

    def run(self, out: Optional[str], duration: Optional[float], size_px: tuple = (1200, 800)) -> int:
        if out is None:
            why = interactive_problem()
            if why:
                print(f"orient plot: {why} (the plot is written at the end)", file=sys.stderr)
                self.session.link.close()
                return 2
        else:
            try:
                check_image_output(out)
            except OutputProblem as e:
                print(f"orient plot: {e}", file=sys.stderr)
                self.session.link.close()
                return 1
        self.thread.start()
        try:
            if out is not None:
                # Headless: collect for the duration (or until the stream ends), then draw what was collected.
                t0 = time.monotonic()
                try:
                    while not self.stop.is_set() and (duration is None or time.monotonic() - t0 < duration):
                        time.sleep(0.05)
                except KeyboardInterrupt:
                    pass  # Ctrl-C ends the collection; what came so far is drawn
                self.stop.set()
                self.thread.join(timeout=2)
                t, q, rpy, count = self.buf.snapshot()
                ok = np.isfinite(t)
                if not ok.any():
                    c = self.session.decoder.counters
                    if c.frames_ok == 0 and (c.garbage_bytes or self.session.decoder.pending):
                        print(f"orient plot: {self.session.link.name}: bytes but no valid Orient frame: not the "
                              f"binary protocol (device in --format text? wrong --baud?)", file=sys.stderr)
                        return 8
                    print(f"orient plot: no orientation received ({self.end_reason or 'nothing decoded'})",
                          file=sys.stderr)
                    return 1
                fig = figure_for(t[ok], q[ok], rpy[ok], title=f"{self.session.link.name}: last {self.window:g} s",
                                 size_px=size_px)
                save(fig, out)
                print(f"orient plot: wrote {out} ({count} orientation frames)", file=sys.stderr)
                if self.invalid:
                    print(f"orient plot: {self.invalid} frames with an invalid quaternion (NaN, inf, zero) not drawn",
                          file=sys.stderr)
                return self.exit_code(duration)
            import matplotlib.pyplot as plt
            from matplotlib.animation import FuncAnimation

            self.build(size_px)
            self._anim = FuncAnimation(self.fig, self.update, interval=1000 / 30, blit=True,
                                       cache_frame_data=False)
            if duration is not None:
                timer = self.fig.canvas.new_timer(interval=int(duration * 1000))
                timer.add_callback(plt.close, self.fig)
                timer.start()
            plt.show()
            return self.exit_code(duration)
        except KeyboardInterrupt:
            return 0
        finally:
            self.stop.set()
            self.session.link.close()
