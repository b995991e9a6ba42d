# SPDX-License-Identifier: MIT
"""``imusim plot``: a trace's signals and truth on one figure, for a person to look at (matplotlib, Agg)."""
from __future__ import annotations

from typing import Optional

import numpy as np


def plot_trace(trace, path: str, title: Optional[str] = None) -> None:
    """Gyro (dps), accelerometer (m/s²), magnetometer (µT, dots where measured) and truth roll/pitch/yaw (deg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [("gyro", trace.gyr * (180.0 / np.pi), "gyro (dps)"), ("acc", trace.acc, "accel (m/s²)")]
    if trace.mag is not None:
        rows.append(("mag", trace.mag, "mag (µT)"))
    if trace.quat is not None:
        from orient.rotation import quat_to_rpy

        rpy = np.full((len(trace), 3), np.nan)
        ok = np.isfinite(trace.quat).all(axis=1)
        if ok.any():
            rpy[ok] = np.degrees(quat_to_rpy(trace.quat[ok]))
        rows.append(("truth", rpy, "truth roll/pitch/yaw (deg)"))
    fig, axes = plt.subplots(len(rows), 1, figsize=(11, 2.2 * len(rows) + 0.6), sharex=True, squeeze=False)
    t = trace.t
    labels = {"truth": ("roll", "pitch", "yaw")}
    for ax, (key, data, ylabel) in zip(axes[:, 0], rows):
        names = labels.get(key, ("x", "y", "z"))
        for i, c in enumerate(("tab:red", "tab:green", "tab:blue")):
            y = data[:, i]
            if key == "mag" and np.isnan(y).mean() > 0.05:
                ok = np.isfinite(y)
                ax.plot(t[ok], y[ok], ".", ms=2, color=c, label=names[i])
            else:
                ax.plot(t, y, lw=0.8, color=c, label=names[i])
        if key == "mag" and "mag_disturbance_s" in trace.meta:
            try:  # the generator's disturbance window, shaded so a person sees where the field is not the Earth's
                on, off = (float(v) for v in trace.meta["mag_disturbance_s"].split(","))
                ax.axvspan(on, off, color="tab:orange", alpha=0.15, lw=0, label="disturbance")
            except ValueError:
                pass
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    if trace.moving is not None and not trace.moving.all() and trace.moving.any():
        for ax in axes[:, 0]:
            ax.fill_between(t, 0, 1, where=~trace.moving, transform=ax.get_xaxis_transform(), color="0.85",
                            alpha=0.5, lw=0, label="_not scored")
    axes[-1, 0].set_xlabel("t (s)")
    if title:
        fig.suptitle(title[:160], fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
