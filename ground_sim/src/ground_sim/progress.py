"""A one-line progress bar on stderr: simulated time, cycles per second, ETA."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total_cycles: int, period_s: float, enabled: bool = True, every_s: float = 0.5) -> None:
        self.total = max(total_cycles, 1)
        self.period = period_s
        self.enabled = enabled
        self.every = every_s
        self.start = time.monotonic()
        self._last = 0.0

    def update(self, cycle: int, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self._last < self.every:
            return
        self._last = now
        elapsed = max(now - self.start, 1e-9)
        rate = cycle / elapsed
        frac = min(cycle / self.total, 1.0)
        eta = (self.total - cycle) / rate if rate > 0 else float("inf")
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  sim {cycle * self.period:9.1f} s  "
                         f"{rate:7.1f} cyc/s  ETA {eta:6.0f} s ")
        sys.stderr.flush()

    def close(self, cycle: int) -> None:
        if self.enabled:
            self.update(cycle, force=True)
            sys.stderr.write("\n")
            sys.stderr.flush()
