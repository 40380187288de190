"""Did it pass: the success criteria of a run, each with its value, limit and verdict.

Read from ``summary.json`` alone (its ``final`` errors, ``cone_violations`` and the scenario's ``success``
limits), so the terminal line and the HTML report say the same thing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

PASS, FAIL = "\u2713", "\u2717"  # check mark, ballot x


@dataclass(frozen=True)
class Criterion:
    name: str          # what is judged, in plain words
    short: str         # the same in one or two words, for the terminal line
    key: str           # the summary field
    value: float
    limit: float
    unit: str
    digits: int        # decimals to show

    @property
    def ok(self) -> bool:
        return self.value <= self.limit

    def text(self, value: float | None = None) -> str:
        x = self.value if value is None else value
        return f"{x:.{self.digits}f} {self.unit}".strip()


BERTHING = (("docking-port position error", "position", "pos_err_m", "m", 3),
            ("docking-port relative speed", "speed", "speed_mps", "m/s", 4),
            ("relative attitude error", "attitude", "att_err_deg", "deg", 2),
            ("relative angular rate", "rate", "rate_dps", "deg/s", 3))
ATTITUDE = (("pointing error", "pointing", "att_err_deg", "deg", 3),)


def criteria(summary: dict[str, Any]) -> list[Criterion]:
    """The criteria of the run's success kind; [] if the summary does not carry the limits."""
    ok = summary.get("success")
    final = summary.get("final") or {}
    if not isinstance(ok, dict) or "kind" not in ok:
        return []
    rows = BERTHING if ok["kind"] == "berthing" else ATTITUDE
    out = [Criterion(name, short, key, float(final[key]), float(ok[key]), unit, digits)
           for name, short, key, unit, digits in rows if key in final and key in ok]
    if ok["kind"] == "berthing" and float(ok.get("cone_range_m", 0.0)) > 0.0:
        out.append(Criterion(f"approach-cone violations within {ok['cone_range_m']:g} m", "cone", "cone_violations",
                             float(summary.get("cone_violations", 0)), 0.0, "cycles", 0))
    return out


def final_line(summary: dict[str, Any], run_dir: Path) -> str:
    """One line: outcome, each criterion with its mark, delta-v, wall time, where the report is."""
    parts = [str(summary.get("outcome", "?")).upper()]
    if summary.get("reason"):
        parts[0] += f" ({summary['reason']})"
    for c in criteria(summary):
        parts.append(f"{c.short} {c.text()} {PASS if c.ok else FAIL}")
    dv = f"\u0394v {float(summary.get('delta_v_mps', 0.0)):.3f} m/s"
    block = summary.get("delta_v")
    if isinstance(block, dict) and "commanded_mps" in block:
        dv += f" delivered, {float(block['commanded_mps']):.3f} commanded"
    parts.append(dv)
    parts.append(f"wall {float(summary.get('wall_time_s', 0.0)):.1f} s")
    report = run_dir / "report" / "index.html"
    parts.append(f"report {report}" if report.exists() else f"run {run_dir}")
    return " | ".join(parts)
