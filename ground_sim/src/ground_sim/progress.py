"""Progress of a run on stderr: simulated time, cycles per second, ETA (tqdm).

Shown only when stderr is a terminal, so logs and pipes never get ``\\r`` frames; ``close`` leaves the bar
at the cycle the run really ended on (a run that ends early does not freeze at its last update).
"""

from __future__ import annotations

import sys
from typing import IO

from tqdm import tqdm


class Progress:
    def __init__(self, total_cycles: int, period_s: float, enabled: bool = True, every_s: float = 0.5,
                 stream: IO[str] | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled and self.stream.isatty()
        self.period = period_s
        self._bar: tqdm | None = None  # type: ignore[type-arg]
        if self.enabled:
            self._bar = tqdm(total=max(total_cycles, 1), unit="cycle", mininterval=every_s, file=self.stream,
                             dynamic_ncols=True, leave=True, desc="sim 0.0 s",
                             bar_format="{desc} {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} cycles "
                                        "[{elapsed}<{remaining}, {rate_fmt}]")
        self._n = 0

    def update(self, cycle: int, force: bool = False) -> None:
        if self._bar is None:
            return
        step, self._n = cycle - self._n, cycle
        self._bar.set_description_str(f"sim {cycle * self.period:.1f} s", refresh=False)
        self._bar.update(step)
        if force:
            self._bar.refresh()

    def close(self, cycle: int) -> None:
        if self._bar is None:
            return
        self.update(cycle)
        if cycle < self._bar.total:  # ended early: say so at the cycle it ended on
            self._bar.set_description_str(f"ended at sim {cycle * self.period:.1f} s", refresh=False)
        self._bar.refresh()
        self._bar.close()
        self._bar = None
