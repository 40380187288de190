"""Run totals of counters that the ICD carries in fewer bits than a run can count.

``GNC_TLM_RX`` carries the flight receiver's reject counts in 10-bit signals, sent modulo 1024
(``flight_sw/src/io/tx.c``). Accumulating the difference between successive values modulo the signal
range gives the run's exact total as long as fewer than 1024 rejects of one kind happen between two
telemetry frames (one per cycle): the ground sees the true count however long the run.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ground_sim import icd


class WrappedCounters:
    """Unwraps the ``rej_*`` signals of GNC_TLM_RX into run totals."""

    def __init__(self, message: str = "GNC_TLM_RX", prefix: str = "rej_") -> None:
        msg = icd.load_database().get_message_by_name(message)
        self._mod = {s.name: int(s.maximum) + 1 for s in msg.signals if s.name.startswith(prefix)}
        self._last: dict[str, int] = {}
        self._total: dict[str, int] = dict.fromkeys(self._mod, 0)

    def update(self, signals: Mapping[str, Any]) -> None:
        for name, mod in self._mod.items():
            if name not in signals:
                continue
            x = int(signals[name])
            prev = self._last.get(name, 0)  # the flight starts counting at 0
            self._total[name] += (x - prev) % mod
            self._last[name] = x

    def totals(self) -> dict[str, int]:
        return dict(self._total)
