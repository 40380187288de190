"""16 pulsed RCS thrusters ([B21] §5.2, eqs 25-32; seed notes 1.12, G9, G20).

A command is one on-time per thruster for the control period starting now
(PWM: thruster j is commanded on over [t, t + t_on,j]). Each firing becomes a
``Pulse`` with its own magnitude and direction:

* minimum on/off time: t_on < t_min,on is dropped; t_off < t_min,off fires the whole period;
* eq (26) impulse-bit efficiency η(t_on, t_off) and eq (25)/(27) random variation
  F̄ = F η (1 + δη), δη ~ N(0, σ_η(t_on)²);
* misalignment about the two axes normal to the nominal direction: external
  (uniform, drawn once per run) plus internal (Gaussian, redrawn every firing);
* eq (28) rise/fall: first-order lag with unit steady-state gain (A = b) and delay τ;
* latch valves (``isolated``, bit j: the flight's GNC_VALVE.iso_mask): a closed latch valve cuts the
  propellant line upstream of thruster j's valve, so j produces nothing, whatever its valve does
  (a stuck-open valve included); a pulse already in flight keeps its tail.

With ``ideal=True`` all of the above are off: rectangular pulses of exactly F over
the commanded on-time along the nominal directions.

Within an integration segment bounded by the pulses' (delayed) switching instants
the body force and torque are exactly ``A + B exp(-(t - a)/T)``; ``segment`` returns
those coefficients, and ``impulses`` integrates each thruster's thrust in closed form
(the delta-v accounting of [B21] Table 5 is Σ_j ∫ |F_j| dt / m).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground_sim.dynamics.vec3 import cross, norm

from ground_sim.icd import THRUSTER_COUNT
from ground_sim.kernels import PulseAxes, SegmentCoefficients
from ground_sim.vehicle.config import ThrusterConfig

Arr = NDArray[np.float64]
N_THRUSTERS = THRUSTER_COUNT  # the vehicle file's layout has exactly the ICD's count
BREAKPOINT_MERGE_S = 1e-9   # switching instants closer than this are one integration breakpoint
_TAIL_TIME_CONSTANTS = 40.0   # exp(-40) ~ 4e-18: a pulse's tail is negligible after this many T


def ideal_valves(cfg: ThrusterConfig) -> ThrusterConfig:
    """The valves of ``ideal=True``: any commanded on-time is fired as commanded (no minimum on- or
    off-time), eta = 1 (c1 = 0), no noise, misalignment, lag or delay. The one source of the ideal model,
    for the simulator and for the flight's ideal configuration (``ground-sim tables generate``)."""
    return dataclasses.replace(cfg, min_on_time_s=0.0, min_off_time_s=0.0, c1=0.0, sigma_min=0.0, sigma_coef1=0.0,
                               sigma_sat=0.0, internal_sigma_rad=0.0, external_max_rad=0.0, time_constant_s=0.0,
                               delay_s=0.0)


def efficiency(t_on_s: float, t_off_s: float, c1: float, c2: float) -> float:
    """Eq (26): η = exp(-c1 / (1000 t_on + c2 / (1000 t_off))); continuous firing (t_off = 0) gives 1."""
    if t_on_s <= 0.0:
        return 0.0
    denom = 1000.0 * t_on_s + (c2 / (1000.0 * t_off_s) if t_off_s > 0.0 else math.inf)
    return math.exp(-c1 / denom)


def efficiency_sigma(t_on_s: float, cfg: ThrusterConfig) -> float:
    """Eq (27): σ_η = min(max(σ_min, coef1 (1000 t_on)^coef2), σ_sat)."""
    return min(max(cfg.sigma_min, cfg.sigma_coef1 * (1000.0 * t_on_s) ** cfg.sigma_coef2), cfg.sigma_sat)


def normal_basis(d: Arr) -> tuple[Arr, Arr]:
    """Two unit vectors completing the unit vector d to a right-handed orthonormal basis."""
    helper = (1.0, 0.0, 0.0) if abs(d[0]) < 0.9 else (0.0, 1.0, 0.0)
    e1 = cross(d, helper)
    n = norm(e1)
    e1 = np.array([x / n for x in e1.tolist()])
    return e1, cross(d, e1)


def tilt(d: Arr, a1: float, a2: float) -> Arr:
    """d rotated by the small angles a1, a2 (rad) about its two normal axes (exact rotation).

    Per component in plain floats, the operations numpy did on the arrays (phi = a1 e1 + a2 e2, k = phi / th,
    d cos th + (k × d) sin th): the same bits at a fraction of numpy's per-call cost.
    """
    e1, e2 = normal_basis(d)
    th = math.hypot(a1, a2)
    if th == 0.0:
        return d.copy()
    k = [(a1 * x + a2 * y) / th for x, y in zip(e1.tolist(), e2.tolist())]
    c, s = math.cos(th), math.sin(th)
    # Rodrigues; k ⟂ d so the k(k·d) term vanishes.
    return np.array([x * c + y * s for x, y in zip(_plain3(d), cross(k, d).tolist())])


def _plain3(d: Arr) -> list[float]:
    return d.tolist() if isinstance(d, np.ndarray) else [float(x) for x in d]


@dataclass(frozen=True)
class Pulse:
    thruster: int
    t_start: float          # s, delayed start of the commanded on-time
    t_end: float            # s, delayed end
    magnitude_n: float      # F̄
    direction: Arr          # unit, body axes (misaligned)
    lever: Arr              # position × direction, m


@dataclass(frozen=True)
class Segment:
    """Force/torque on [a, b]: X(t) = X_A + X_B exp(-(t - a)/T) (T = 0: X_B unused)."""

    a: float
    b: float
    time_constant_s: float
    force_a: Arr
    force_b: Arr
    torque_a: Arr
    torque_b: Arr
    mag_a: Arr              # per-thruster scalar thrust coefficients (16,)
    mag_b: Arr

    def force_torque(self, t: float) -> tuple[Arr, Arr]:
        if self.time_constant_s == 0.0:
            return self.force_a, self.torque_a
        e = math.exp(-(t - self.a) / self.time_constant_s)
        return self.force_a + self.force_b * e, self.torque_a + self.torque_b * e

    def impulses(self) -> Arr:
        """∫_a^b |F_j| dt per thruster, N·s (closed form)."""
        dt = self.b - self.a
        if self.time_constant_s == 0.0:
            return self.mag_a * dt
        tc = self.time_constant_s
        return self.mag_a * dt + self.mag_b * tc * (-math.expm1(-dt / tc))


class ThrusterSet:
    """The 16 thrusters of one run: command -> pulses -> piecewise-smooth force and torque."""

    def __init__(self, cfg: ThrusterConfig, rng: np.random.Generator, ideal: bool = False) -> None:
        self.cfg = ideal_valves(cfg) if ideal else cfg
        self.ideal = ideal
        self._rng = rng
        self.positions = cfg.positions_m
        if ideal or cfg.external_max_rad == 0.0:
            self.mounted = cfg.directions.copy()
            self.external_angles = np.zeros((N_THRUSTERS, 2))
        else:
            self.external_angles = rng.uniform(-cfg.external_max_rad, cfg.external_max_rad, size=(N_THRUSTERS, 2))
            self.mounted = np.array([tilt(cfg.directions[j], *self.external_angles[j]) for j in range(N_THRUSTERS)])
        # each firing's misaligned axis and lever, compiled (the same bits as tilt and cross)
        self._axes = None if ideal else PulseAxes(self.mounted, self.positions)
        self.time_constant_s = 0.0 if ideal else cfg.time_constant_s
        self.delay_s = 0.0 if ideal else cfg.delay_s
        self.pulses: list[Pulse] = []
        # segment(): the coefficients compiled, from a table of the active pulses (reloaded after a change)
        self._coefficients = SegmentCoefficients(N_THRUSTERS)
        self._loaded: list[Pulse] | None = None
        self.dropped_min_on = 0       # commands below the minimum on-time (counted, not fired)
        self.thrust_factor = np.ones(N_THRUSTERS)  # < 1: a degraded thruster (fault injection)
        self.isolated = 0             # latch valves closed, bit j = thruster j (GNC_VALVE.iso_mask)
        self.isolated_periods = np.zeros(N_THRUSTERS, dtype=np.int64)  # on-times cut by a closed latch valve

    def set_isolated(self, mask: int) -> None:
        """Latch valves as the flight last commanded them (bit j closed: thruster j isolated)."""
        if not 0 <= mask < (1 << N_THRUSTERS):
            raise ValueError(f"iso_mask: expected 0..{(1 << N_THRUSTERS) - 1}, got {mask!r}")
        self.isolated = int(mask)

    def b_matrix(self) -> Arr:
        """Nominal 6x16 allocation matrix, columns [d_j; p_j × d_j] ([B21] (32))."""
        d = self.cfg.directions
        return np.vstack((d.T, np.cross(self.positions, d).T))

    def effective_on_time(self, t_on: float, period_s: float) -> float:
        # Ideal valves (ideal_valves): both minima are 0, so every on-time in [0, period] passes unchanged.
        if t_on < self.cfg.min_on_time_s:
            if t_on > 0.0:
                self.dropped_min_on += 1
            return 0.0
        if period_s - t_on < self.cfg.min_off_time_s:
            return period_s
        return t_on

    def command(self, t0_s: float, on_times_s: ArrayLike, period_s: float) -> list[Pulse]:
        """Turn one PWM command into pulses (appended to the active list and returned)."""
        ton = np.asarray(on_times_s, dtype=np.float64)
        if ton.shape != (N_THRUSTERS,):
            raise ValueError(f"on_times_s: expected 16 values, got shape {ton.shape}")
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f"period_s: expected a finite number > 0, got {period_s!r}")
        vals = ton.tolist()         # plain floats: this runs every cycle, numpy's per-call cost dominated it
        lim = period_s * (1.0 + 1e-12)
        for j, x in enumerate(vals):
            if not 0.0 <= x <= lim:     # also NaN
                raise ValueError(f"on_times_s[{j}]: expected 0 <= t_on <= period ({period_s:g} s), got {ton[j]!r}")
        new: list[Pulse] = []
        for j in range(N_THRUSTERS):
            if vals[j] == 0.0:
                continue                # effective_on_time(0) is 0: nothing to fire or count
            if self.isolated >> j & 1:
                self.isolated_periods[j] += 1   # no propellant reaches the valve: no pulse, no draw
                continue
            t_on = self.effective_on_time(min(vals[j], period_s), period_s)
            if t_on <= 0.0:
                continue
            if self._axes is None:
                mag, d = self.cfg.force_n * float(self.thrust_factor[j]), self.cfg.directions[j]
                lever = cross(self.positions[j], d)
            else:
                eta = efficiency(t_on, period_s - t_on, self.cfg.c1, self.cfg.c2)
                deta = float(self._rng.normal(0.0, efficiency_sigma(t_on, self.cfg)))
                mag = self.cfg.force_n * eta * max(1.0 + deta, 0.0) * float(self.thrust_factor[j])
                a1, a2 = self._rng.normal(0.0, self.cfg.internal_sigma_rad, size=2).tolist()
                axis = self._axes(j, a1, a2, math.hypot(a1, a2))    # tilt(mounted[j], a1, a2), its lever
                d, lever = axis[0:3], axis[3:6]
            ts = t0_s + self.delay_s
            new.append(Pulse(j, ts, ts + t_on, mag, d, lever))
        if new:
            self.pulses = [*self.pulses, *new]   # a new list: segment() reloads its table on a change
        return new

    def breakpoints(self, a: float, b: float) -> list[float]:
        """Sorted switching instants strictly inside (a, b), plus a and b.

        Instants closer than BREAKPOINT_MERGE_S are one: switching times computed two ways (e.g. an
        on-time end and a delay) can differ by rounding, and a sub-nanosecond segment makes the
        integrator fail ("step size too small"). Merging moves a switch by < 1 ns: < 1e-8 N s.
        """
        inside = sorted({s for p in self.pulses for s in (p.t_start, p.t_end)
                         if a + BREAKPOINT_MERGE_S < s < b - BREAKPOINT_MERGE_S})
        pts = [a]
        for s in inside:
            if s - pts[-1] > BREAKPOINT_MERGE_S:
                pts.append(s)
        pts.append(b)
        return pts

    def segment(self, a: float, b: float) -> Segment:
        """Force/torque coefficients on [a, b], which must not contain a switching instant inside
        (``segment_reference`` compiled: ``gxk_segment_coefficients``, the same operations)."""
        if self._loaded is not self.pulses:    # command() and prune() make a new list
            self._coefficients.load([(float(p.thruster), p.t_start, p.t_end, p.magnitude_n, *p.direction.tolist(),
                                      *p.lever.tolist()) for p in self.pulses])
            self._loaded = self.pulses
        o = self._coefficients(a, b, self.time_constant_s)
        n = N_THRUSTERS
        return Segment(a, b, self.time_constant_s, o[0:3], o[3:6], o[6:9], o[9:12], o[12:12 + n], o[12 + n:12 + 2 * n])

    def segment_reference(self, a: float, b: float) -> Segment:
        """``segment`` in Python: the reference the compiled coefficients are tested against."""
        m = 0.5 * (a + b)
        tc = self.time_constant_s
        # float accumulators: numpy's per-call cost on 3-vectors dominated this per-segment loop
        f_a, f_b, n_a, n_b = [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3
        ma, mb = np.zeros(N_THRUSTERS), np.zeros(N_THRUSTERS)
        for p in self.pulses:
            if m < p.t_start:
                continue
            if tc == 0.0:
                if m < p.t_end:
                    ca, cb = p.magnitude_n, 0.0
                else:
                    continue
            elif m < p.t_end:
                ca, cb = p.magnitude_n, -p.magnitude_n * math.exp(-(a - p.t_start) / tc)
            else:
                ca, cb = 0.0, p.magnitude_n * (math.exp(-(a - p.t_end) / tc) - math.exp(-(a - p.t_start) / tc))
            d, lev = p.direction.tolist(), p.lever.tolist()
            for i in range(3):
                f_a[i] += ca * d[i]
                f_b[i] += cb * d[i]
                n_a[i] += ca * lev[i]
                n_b[i] += cb * lev[i]
            ma[p.thruster] += ca
            mb[p.thruster] += cb
        fa, fb, na, nb = np.array(f_a), np.array(f_b), np.array(n_a), np.array(n_b)
        return Segment(a, b, tc, fa, fb, na, nb, ma, mb)

    def prune(self, t: float) -> None:
        """Forget pulses whose thrust (including the tail) is over by time t."""
        horizon = _TAIL_TIME_CONSTANTS * self.time_constant_s
        kept = [p for p in self.pulses if p.t_end + horizon > t]
        if len(kept) != len(self.pulses):
            self.pulses = kept
