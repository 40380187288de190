"""Δv accounting both ways: delivered (the truth's impulses) and commanded (thrust × commanded on-time),
each split per flight mode and per use (translation, attitude).

* **Delivered** is the truth's Σ_j ∫|F_j| dt / m of each step (``Truth.step``, the summary's historical
  ``delta_v_mps``): short non-ideal pulses count with their impulse-bit efficiency η (eq 26), faults with
  what the thrusters really did.
* **Commanded** is Σ_j F t_on,j / m with the on-times the flight commanded (before any injected fault):
  what the flight asked for, η = 1.
* **Use split** (one rule for both): each cycle, the flight's commanded body wrench is put through the
  allocation's own superposition (the vehicle's LUT, ``delta_j = Σ_i max(±tau_i, 0) L±_ij``) once with the
  force part only and once with the torque part only; thruster j's on-time (and its delivered impulse)
  is split in the ratio of those two duties. A thruster that fires with no demand on it this cycle (the
  allocation's carried remainder, or a stuck valve) keeps the split of its last demanded firing
  (translation if it never had one).
* **Mode split**: by the mode of the flight's status of the cycle that commanded the on-times ("none"
  when no status arrived).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground_sim import memo
from ground_sim.kernels import DvSplit
from ground_sim.tables.thruster_lut import ThrusterLut, build_lut, layout_from_vehicle

Arr = NDArray[np.float64]
USES = ("translation", "attitude")


def _floats(x: Arr) -> list[float]:
    return x.tolist() if isinstance(x, np.ndarray) else [float(v) for v in x]


@lru_cache(maxsize=4)
def _lut(vehicle_path: str) -> ThrusterLut:
    """The vehicle's LUT (24 HiGHS LPs, ~50 ms: a tenth of a short run's set-up), memoised per machine
    (``ground_sim.memo``: keyed by the layout the LUT is built from, the LUT's code and the numpy/scipy
    versions)."""
    import scipy

    from ground_sim.tables import thruster_lut

    layout = layout_from_vehicle(vehicle_path)
    path = memo.path_for("thruster-lut", [float(layout.force_n).hex(), layout.positions_m.astype("<f8").tobytes(),
                                          layout.directions.astype("<f8").tobytes(), Path(thruster_lut.__file__),
                                          f"{np.__version__} {scipy.__version__}"])
    doc = memo.load(path)
    try:
        pos, neg = (np.array(memo.floats(doc[k])) for k in ("pos", "neg"))
        if pos.shape == neg.shape == (6, layout.count):
            return ThrusterLut(pos, neg, layout)
    except (ValueError, KeyError, TypeError):
        pass   # absent or unreadable: build it
    lut = build_lut(layout)
    memo.store(path, {"pos": memo.hex_floats(lut.pos.tolist()), "neg": memo.hex_floats(lut.neg.tolist())})
    return lut


@dataclass
class _Bucket:
    delivered: Arr = field(default_factory=lambda: np.zeros(2))  # [translation, attitude] m/s
    commanded: Arr = field(default_factory=lambda: np.zeros(2))
    firings: int = 0  # thruster-periods with a commanded on-time > 0

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"delivered_mps": float(self.delivered.sum()),
                               "commanded_mps": float(self.commanded.sum()), "firings": self.firings}
        for i, use in enumerate(USES):
            out[f"delivered_{use}_mps"] = float(self.delivered[i])
            out[f"commanded_{use}_mps"] = float(self.commanded[i])
        return out


class DeltaVAccount:
    """Per-cycle bookkeeping: ``command`` with the flight's outputs, then ``deliver`` with the truth step."""

    def __init__(self, vehicle_path: str, mass_kg: float, mode_names: dict[int, str]) -> None:
        lut = _lut(vehicle_path)
        # the split, compiled (gx_kernels.h, gxk_dv_split): the force and the torque duties
        # (delta_j = sum_i max(+-tau_i, 0) L+-_ij, i in order, each product rounded, no fma), the attitude
        # fraction (kept from the last demanded firing where nothing is demanded), [translation, attitude]
        self._force_n, self._mass = float(lut.layout.force_n), float(mass_kg)
        self._kernel = DvSplit(lut.pos, lut.neg, self._force_n, self._mass)
        self._names = dict(mode_names)
        self._att_frac = np.zeros(self._kernel.n)   # attitude share of each thruster's current firing
        #                                             (that of its last demanded firing: the kernel's last_frac)
        self._bucket: _Bucket | None = None
        self.total = _Bucket()
        self.by_mode: dict[str, _Bucket] = {}
        self.firing_cycles = 0             # periods with any thruster commanded on

    def command(self, mode: int | None, force_n: Arr, torque_nm: Arr, on_times_s: Arr) -> None:
        """The flight's commanded wrench and on-times of this cycle (before any injected fault)."""
        name = self._names.get(int(mode), str(mode)) if mode is not None else "none"
        self._bucket = self._bucket_of(name)
        # (tolist: plain floats; any() over a numpy array makes a scalar object per element)
        if not (any(_floats(force_n)) or any(_floats(torque_nm)) or any(_floats(on_times_s))):
            # Nothing demanded, nothing fired (most cycles of a hold): the general case below gives
            # exactly this (zero duties keep every split, zero on-times add +0.0 to sums that are >= +0.0)
            self._att_frac = self._kernel.last_frac.copy()
            return
        n_fired, self._att_frac = self._kernel(force_n, torque_nm, on_times_s)
        split = self._kernel.split
        for b in (self.total, self._bucket):
            b.commanded += split
            b.firings += n_fired
        self.firing_cycles += int(n_fired > 0)

    def _bucket_of(self, name: str) -> _Bucket:
        b = self.by_mode.get(name)
        if b is None:
            b = self.by_mode[name] = _Bucket()
        return b

    def deliver(self, impulses_ns: Arr) -> None:
        """The truth's impulse per thruster over the step just flown [N s]."""
        if self._bucket is None:
            self._bucket = self._bucket_of("none")
        if not any(_floats(impulses_ns)):
            # no impulse: the split adds +0.0 to sums that are >= +0.0 (the general case, exactly)
            self._bucket = None
            self._att_frac.fill(0.0)   # never shared: command() gives it a copy or a new array
            return
        dv = np.asarray(impulses_ns, dtype=float) / self._mass
        split = np.array([float(np.sum(dv * (1.0 - self._att_frac))), float(np.sum(dv * self._att_frac))])
        self.total.delivered += split
        self._bucket.delivered += split
        self._bucket = None
        self._att_frac = np.zeros_like(self._att_frac)  # (a new array: the split above may still be referenced)

    def summary(self) -> dict[str, Any]:
        """The summary.json block: totals, per use and per mode (modes in order of first use)."""
        out = self.total.as_dict()
        out["firing_cycles"] = self.firing_cycles
        out["by_mode"] = {name: b.as_dict() for name, b in self.by_mode.items()}
        return out
