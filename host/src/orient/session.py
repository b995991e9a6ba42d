# SPDX-License-Identifier: MIT
"""A decoding session over a link: read bytes, decode frames, keep rates and counters for a status line."""
from __future__ import annotations

import time
from typing import List, Tuple

from orient.link import Link
from orient.protocol import Decoder, Message, Orientation, Status


class Session:
    """``poll()`` reads what the link has and returns ``[(host_time, message), ...]``; raises EndOfStream at the
    end. ``host_time`` is time.time() when the bytes were read (the host receive time)."""

    def __init__(self, link: Link, clock=time.monotonic):
        self.link = link
        self.decoder = Decoder()
        self.clock = clock
        self.orientations = 0
        self.messages = 0
        self.device_status: Status | None = None
        self._rate_t0 = clock()
        self._rate_n = 0
        self.rate_hz = 0.0

    def poll(self) -> List[Tuple[float, Message]]:
        data = self.link.read()
        if not data:
            self._update_rate()
            return []
        host_t = time.time()
        msgs = self.decoder.feed(data)
        out = []
        for m in msgs:
            self.messages += 1
            if isinstance(m, Orientation):
                self.orientations += 1
                self._rate_n += 1
            elif isinstance(m, Status):
                self.device_status = m
            out.append((host_t, m))
        self._update_rate()
        return out

    def _update_rate(self) -> None:
        now = self.clock()
        dt = now - self._rate_t0
        if dt >= 1.0:
            self.rate_hz = self._rate_n / dt
            self._rate_n = 0
            self._rate_t0 = now

    def status_line(self) -> str:
        c = self.decoder.counters
        other = c.bad_cobs + c.bad_version + c.unknown_type + c.bad_length + c.oversize
        s = (f"{self.rate_hz:7.1f} frames/s  orientation {self.orientations}  dropped {c.dropped_frames}  "
             f"CRC errors {c.bad_crc}  garbage {c.garbage_bytes} B")
        if other:
            s += f"  other bad frames {other}"
        if c.duplicates or c.reordered or c.seq_resets:
            s += f"  dup {c.duplicates} late {c.reordered} seq resets {c.seq_resets}"
        st = self.device_status
        if st is not None and (st.dropped_samples or st.tx_dropped_frames or st.missed_interrupts):
            s += (f"  device: dropped samples {st.dropped_samples}, tx dropped {st.tx_dropped_frames}, "
                  f"missed interrupts {st.missed_interrupts}")
        return s
