"""The simulator's numeric kernels, compiled ahead of time (``native/gx_kernels.h``), bound with ctypes.

The truth's segment right-hand side and DOP853 step loop, its snapshot, the target's attitude, the
sensors' measurement geometry, the thrusters' firing axes and segment coefficients, the telemetry row's
attitude terms, the contact screen and the Δv account's split: each the Python reference spelled again in C99, operation for operation, so a run
gives the same bits (``tests/python/test_truth_kernels.py``). Built by ``make flight`` into
``build/host/lib/libgx_kernels.so``; loaded once, at the first use, with no compilation at run time.

Each class below owns its kernel's buffers, allocated once with their addresses taken once (reading
``ndarray.ctypes.data`` costs ~2 µs, more than most of these calls): a call copies its inputs into
them, calls the kernel and returns fresh arrays where the caller keeps the result. A copy of a binding
(``copy.deepcopy``) gets buffers of its own.
"""

from __future__ import annotations

import ctypes
import functools
import os
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground_sim.dynamics.constants import AU_MPS2, DU_M, MOON_RADIUS_M, TU_S, VU_MPS

Arr = NDArray[np.float64]
LIBRARY_NAME = "libgx_kernels.so"
#: Overrides the library's path (the sanitizer build of ``make check``).
LIBRARY_ENV = "GROUND_SIM_KERNELS_LIB"

# -- the layout of gx_kernels.h (checked against the library's gxk_layout() at load) ----------------------
SEG_TA, SEG_TC, SEG_TRANSIENT, SEG_KN, SEG_INV_KN = 0, 1, 2, 3, 4
SEG_K, SEG_F, SEG_FA, SEG_NA = 5, 8, 11, 14          # 3 each: k = I⁻¹N_B, f = F_B/m, F_A/m, N_A
SEG_I, SEG_J = 17, 26                                 # 9 each: inertia and its inverse, row-major
SEG_MU, SEG_ECC, SEG_NU0, SEG_M0 = 35, 36, 37, 38
SEG_P, SEG_P15, SEG_P3, SEG_SQRTP, SEG_BETA = 39, 40, 41, 42, 43
SEG_DU, SEG_VU, SEG_TU, SEG_AU, SEG_INV_DU, SEG_INV_VU, SEG_INV_TU, SEG_TU2, SEG_R_MOON = range(44, 53)
SEG_SIZE = 53
N_STATE = 19
WORK_ROWS = 14
SN_RANGE, SN_RHO, SN_RHO_DOT, SN_Q_CL, SN_W_CI, SN_W_CL, SN_Q_CT = 0, 1, 4, 7, 11, 14, 17
SN_RHO_PP, SN_RHO_PP_DOT, SN_TR, SN_TV, SN_CR, SN_CV, SN_NU = 21, 24, 27, 30, 33, 36, 39
SN_C_LM, SN_W_LI, SN_W_LI_DOT, SN_R_L, SN_R_EM_L = 40, 49, 52, 55, 58
SN_SIZE = 61
MEAS_IN, ROW_IN = 29, 11
PULSE_COLS = 10   # [thruster, t_start, t_end, magnitude, axis (3), lever (3)]
_LAYOUT = (SEG_SIZE, N_STATE, WORK_ROWS, SN_SIZE,
           SEG_TA, SEG_TC, SEG_TRANSIENT, SEG_KN, SEG_INV_KN, SEG_K, SEG_F, SEG_FA, SEG_NA, SEG_I, SEG_J, SEG_MU,
           SEG_ECC, SEG_NU0, SEG_M0, SEG_P, SEG_P15, SEG_P3, SEG_SQRTP, SEG_BETA, SEG_DU, SEG_VU, SEG_TU, SEG_AU,
           SEG_INV_DU, SEG_INV_VU, SEG_INV_TU, SEG_TU2, SEG_R_MOON,
           SN_RANGE, SN_RHO, SN_RHO_DOT, SN_Q_CL, SN_W_CI, SN_W_CL, SN_Q_CT, SN_RHO_PP, SN_RHO_PP_DOT, SN_TR,
           SN_TV, SN_CR, SN_CV, SN_NU, SN_C_LM, SN_W_LI, SN_W_LI_DOT, SN_R_L, SN_R_EM_L,
           MEAS_IN, ROW_IN, PULSE_COLS)

#: gxk_integrate's return codes (scipy's idid where one exists).
DONE, CROSSED, TOO_MANY_STEPS, STEP_TOO_SMALL, STIFF = 1, 2, -2, -3, -4

_F8 = 8   # bytes per double: offsets into a buffer's address


def library_path() -> Path:
    from ground_sim.icd import build_dir   # (icd imports cantools: only when a library is needed)
    env = os.environ.get(LIBRARY_ENV)
    return Path(env) if env else build_dir() / "lib" / LIBRARY_NAME


@functools.cache
def library() -> ctypes.PyDLL:
    """The kernels' library, loaded and checked once per process."""
    path = library_path()
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the simulator's compiled kernels are not built (make flight)")
    # PyDLL: the calls keep the GIL (each is a few µs; releasing and taking it back cost ~1 µs a call)
    lib = ctypes.PyDLL(str(path))
    vp, dbl, i32 = ctypes.c_void_p, ctypes.c_double, ctypes.c_int32
    sigs: dict[str, tuple[Any, list[Any]]] = {
        "gxk_layout": (ctypes.c_size_t, [vp, ctypes.c_size_t]),
        "gxk_set_segment": (None, [vp, dbl, dbl, ctypes.c_int, vp, vp, vp, vp, dbl]),
        "gxk_rhs": (None, [dbl, vp, vp, vp]),
        "gxk_segment_coefficients": (ctypes.c_int, [vp, i32, i32, dbl, dbl, dbl, vp]),
        "gxk_integrate": (ctypes.c_int, [dbl, dbl, vp, dbl, dbl, dbl, ctypes.c_int64, vp, vp, vp, vp, vp, vp]),
        "gxk_to_state": (None, [dbl, vp, vp, vp]),
        "gxk_target_state": (None, [dbl, vp, vp, vp, vp]),
        "gxk_snapshot": (None, [dbl, vp, vp, vp, vp, vp, vp, vp]),
        "gxk_measurement": (None, [vp, dbl, ctypes.c_int, dbl, dbl, dbl, dbl, ctypes.c_int, dbl, vp]),
        "gxk_row_geometry": (None, [vp, vp]),
        "gxk_pulse_axis": (None, [vp, dbl, dbl, dbl, vp, vp]),
        "gxk_first_possible_touch": (i32, [dbl] * 14 + [i32, dbl, dbl, dbl, dbl]),
        "gxk_dv_split": (i32, [vp, i32, vp, vp, dbl, dbl, vp, vp, vp]),
    }
    for name, (res, args) in sigs.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args
    got = (ctypes.c_int32 * 128)()
    n = lib.gxk_layout(ctypes.addressof(got), 128)
    if tuple(got[:n]) != _LAYOUT:
        raise RuntimeError(f"{path}: its layout (gx_kernels.h) is not ground_sim.kernels' (rebuild: make flight)")
    return lib


def _address(a: Arr) -> int:
    if a.dtype != np.float64 or not a.flags.c_contiguous:
        raise ValueError("kernel arrays are float64, C-contiguous")
    return int(a.ctypes.data)


class _Kernel:
    """A kernel's binding: its buffers are the instance's numpy arrays; ``_bind`` takes each one's
    address once (as ``<name>_at``), and again in a copy (``copy.deepcopy``, pickle), whose buffers
    are new: a copy never writes into its original's."""

    _lib: ctypes.PyDLL

    def _bind(self) -> None:
        self._lib = library()
        for name, v in list(vars(self).items()):
            if isinstance(v, np.ndarray):
                setattr(self, name + "_at", _address(v))

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in vars(self).items() if not k.endswith("_at") and k != "_lib"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()


def body_parameters(mu: float, i_rows: Any, j_rows: Any, moon: Any) -> Arr:
    """A segment parameter vector with its body, Moon and unit entries (the segment's are set per segment)."""
    p = np.zeros(SEG_SIZE)
    p[SEG_I:SEG_I + 9] = [x for row in i_rows for x in row]
    p[SEG_J:SEG_J + 9] = [x for row in j_rows for x in row]
    p[SEG_MU] = mu
    p[SEG_ECC] = moon.ecc
    p[SEG_NU0] = moon.nu0
    p[SEG_M0] = moon._m0 if moon.ecc != 0.0 else 0.0
    p[SEG_P], p[SEG_P15], p[SEG_P3], p[SEG_SQRTP], p[SEG_BETA] = moon._consts
    p[SEG_DU], p[SEG_VU], p[SEG_TU], p[SEG_AU] = DU_M, VU_MPS, TU_S, AU_MPS2
    p[SEG_INV_DU], p[SEG_INV_VU], p[SEG_INV_TU] = 1.0 / DU_M, 1.0 / VU_MPS, 1.0 / TU_S
    p[SEG_TU2] = TU_S**2
    p[SEG_R_MOON] = MOON_RADIUS_M
    return p


class TruthKernels(_Kernel):
    """One truth's segment integration and snapshot: its parameter vector, state and work buffers.

    ``p``: the vector from ``body_parameters`` (copied). ``atol``: the per-component absolute tolerance
    (the state is integrated as z / atol with atol = 1, as scipy's dop853 is driven). ``target``: the
    target limit cycle's amplitude, period and phase (3 each, fixed for the run); ``ports``: the chaser's
    and the target's port (body axes, m).
    """

    def __init__(self, p: Arr, atol: Arr, target: tuple[Arr, Arr, Arr], ports: tuple[Arr, Arr]) -> None:
        self.p = np.array(p, dtype=float)
        self._atol = np.array(atol, dtype=float)
        self._inv_atol = 1.0 / self._atol
        self._work = np.zeros((WORK_ROWS, N_STATE))
        self.z = np.zeros(N_STATE)           # the segment's state, integrated in place
        self.last_z = np.zeros(N_STATE)      # the state at the last accepted step
        self._y = np.zeros(N_STATE)
        self._seg = np.zeros(12)             # k, f, force_a, torque_a
        self._t_last = np.zeros(1)
        self._target = np.concatenate([np.asarray(v, dtype=float) for v in target])   # amplitude, period, phase
        self._ports = np.concatenate([np.asarray(v, dtype=float) for v in ports])
        self._rec = np.zeros(SN_SIZE + 7)    # snapshot record, then q_t/l and ω_t/l
        if self.p.shape != (SEG_SIZE,) or self._atol.shape != (N_STATE,) or self._target.shape != (9,) \
                or self._ports.shape != (6,):
            raise ValueError("truth kernels: p (SEG_SIZE), atol (19), target (3 x 3), ports (2 x 3) expected")
        self._bind()

    def integrate(self, a: float, b: float, y: Arr, h: float, hmax: float, rtol: float, nmax: int, *,
                  t_a: float, tc: float, transient: bool, k: Any, f: Any, force_a: Any, torque_a: Any,
                  inv_mass: float) -> tuple[int, float]:
        """One segment [a, b] from y (``gxk_integrate``): (code, t). The state reached is ``self.z``
        (segment variables); on CROSSED, ``self.last_z`` is the state at t, the last step's start."""
        s, at = self._seg, self._seg_at
        s[0:3], s[3:6], s[6:9], s[9:12] = k, f, force_a, torque_a
        lib = self._lib
        lib.gxk_set_segment(self.p_at, t_a, tc, int(transient), at, at + 3 * _F8, at + 6 * _F8, at + 9 * _F8,
                            inv_mass)
        self.z[:] = y
        code = lib.gxk_integrate(a, b, self.z_at, h, hmax, rtol, nmax, self.p_at, self._atol_at, self._inv_atol_at,
                                 self._work_at, self.last_z_at, self._t_last_at)
        return int(code), float(self._t_last[0])

    def state_at(self, t: float) -> Arr:
        """The physical state at t from ``self.z`` (``gxk_to_state``; a segment with a transient)."""
        self._lib.gxk_to_state(t, self.z_at, self.p_at, self._y_at)
        return self._y.copy()

    def snapshot(self, t: float, y: Arr) -> Arr:
        """The snapshot record of the state y at t (``SN_*`` layout), then q_t/l (4) and ω_t/l (3)."""
        self._y[:] = y
        rec = self._rec_at
        tl = rec + SN_SIZE * _F8
        ta, pt = self._target_at, self._ports_at
        self._lib.gxk_target_state(t, ta, ta + 3 * _F8, ta + 6 * _F8, tl)
        self._lib.gxk_snapshot(t, self._y_at, self.p_at, tl, tl + 4 * _F8, pt, pt + 3 * _F8, rec)
        return self._rec.copy()


def rhs(t: float, z: Arr, p: Arr) -> Arr:
    """ż of one segment (``gxk_rhs``): for tests, not the hot path."""
    z = np.ascontiguousarray(z, dtype=float)
    out = np.empty(N_STATE)
    library().gxk_rhs(t, _address(z), _address(out), _address(p))
    return out


def set_segment(p: Arr, *, t_a: float, tc: float, transient: bool, k: Any, f: Any, force_a: Any, torque_a: Any,
                inv_mass: float) -> None:
    """Fill a parameter vector's segment entries (``gxk_set_segment``): for tests, not the hot path."""
    s = np.array([*k, *f, *force_a, *torque_a], dtype=float)
    a = _address(s)
    library().gxk_set_segment(_address(p), t_a, tc, int(transient), a, a + 3 * _F8, a + 6 * _F8, a + 9 * _F8,
                              inv_mass)


class MeasurementGeometry(_Kernel):
    """The sensors' measurement geometry after their random draws (``gxk_measurement``)."""

    def __init__(self) -> None:
        self._in = np.zeros(MEAS_IN)
        self._out = np.zeros(18)
        self._bind()

    def __call__(self, rho: Arr, rho_dot: Arr, q_cl: Arr, w_ci: Arr, q_ct: Arr, n_vel: Arr, n_att: Arr,
                 n_rate: Arr, axis: Arr, r: float, valid: bool, r_meas: float, a1: float, a2: float, th: float,
                 wac: bool, u: float) -> Arr:
        """[ρ̃ (3), ρ̃̇ (3), q̃_c/l (4), ω̃ (3), q̃_c/t (4), |ρ̃|], a fresh array."""
        np.concatenate((rho, rho_dot, q_cl, w_ci, q_ct, n_vel, n_att, n_rate, axis), out=self._in)
        self._lib.gxk_measurement(self._in_at, r, int(valid), r_meas, a1, a2, th, int(wac), u, self._out_at)
        return self._out.copy()


class SegmentCoefficients(_Kernel):
    """The pulses' force and torque on a segment (``gxk_segment_coefficients``). ``load`` takes the active
    pulses (rows of ``PULSE_COLS``, in firing order) once per change; each call then gives one segment's
    [F_A, F_B, N_A, N_B (3 each), A, B (one per thruster)], a fresh array."""

    def __init__(self, n_thrusters: int, capacity: int = 64) -> None:
        self.n_thrusters = int(n_thrusters)
        self._table = np.zeros((capacity, PULSE_COLS))
        self._out = np.zeros(12 + 2 * self.n_thrusters)
        self._n = 0
        self._bind()

    def load(self, rows: list[tuple[float, ...]]) -> None:
        n = len(rows)
        if n > self._table.shape[0]:                       # more pulses in flight than ever before
            self._table = np.zeros((2 * n, PULSE_COLS))
            self._bind()
        if n:
            self._table[:n] = rows
        self._n = n

    def __call__(self, a: float, b: float, tc: float) -> Arr:
        rc = self._lib.gxk_segment_coefficients(self._table_at, self._n, self.n_thrusters, a, b, tc, self._out_at)
        if rc != 0:
            raise ValueError(f"segment coefficients: a pulse's thruster index is not in 0..{self.n_thrusters - 1}")
        return self._out.copy()


class PulseAxes(_Kernel):
    """Each firing's thrust axis and lever (``gxk_pulse_axis``: ``thrusters.tilt`` of the mounted direction
    by the drawn internal angles, then position × axis). ``mounted``, ``positions``: (n, 3), body axes,
    fixed for the run (the external misalignment is drawn once), copied here."""

    def __init__(self, mounted: Arr, positions: Arr) -> None:
        self._mounted = np.array(mounted, dtype=float)
        self._positions = np.array(positions, dtype=float)
        self.n = int(self._mounted.shape[0])
        if self._mounted.shape != (self.n, 3) or self._positions.shape != (self.n, 3):
            raise ValueError(f"pulse axes: (n, 3) directions and positions expected, got {self._mounted.shape} "
                             f"and {self._positions.shape}")
        self._out = np.zeros(6)
        self._bind()

    def __call__(self, j: int, a1: float, a2: float, th: float) -> Arr:
        """[axis (3), lever (3)] of thruster j tilted by (a1, a2), th = math.hypot(a1, a2): a fresh array."""
        if not 0 <= j < self.n:
            raise IndexError(f"pulse axes: thruster {j} of {self.n}")
        row = 3 * _F8 * j
        self._lib.gxk_pulse_axis(self._mounted_at + row, a1, a2, th, self._positions_at + row, self._out_at)
        return self._out.copy()


class RowGeometry(_Kernel):
    """The telemetry row's attitude terms (``gxk_row_geometry``), into one reused array."""

    def __init__(self) -> None:
        self._in = np.zeros(ROW_IN)
        self.out = np.zeros(10)
        self._bind()

    def __call__(self, q_cl: Arr, rho: Arr, q_ct: Arr) -> Arr:
        """out[0:4] = canonical(q_c/l), out[4] = pointing angle, out[5] = relative attitude angle (rad);
        the returned array is reused by the next call."""
        b = self._in
        b[0:4], b[4:7], b[7:11] = q_cl, rho, q_ct
        self._lib.gxk_row_geometry(self._in_at, self.out_at)
        return self.out


def first_possible_touch(ax: float, ay: float, az: float, aw: float, a1: float, a2: float, a3: float,
                         bx: float, by: float, bz: float, bw: float, b1: float, b2: float, b3: float,
                         n: int, half_length: float, radius: float, target_radius: float, margin: float) -> int:
    """The first of the substeps i = 1..n from (ρ_a, q_a) to (ρ_b, q_b) whose hull gap may be <= 0 (is
    at most ``margin``); 0 if none (``gxk_first_possible_touch``, the contact screen of ``judge``)."""
    return int(library().gxk_first_possible_touch(ax, ay, az, aw, a1, a2, a3, bx, by, bz, bw, b1, b2, b3, n,
                                                  half_length, radius, target_radius, margin))


class DvSplit(_Kernel):
    """The Δv account's split of one firing cycle (``gxk_dv_split``). pos, neg: the LUT's (6, n) rows."""

    def __init__(self, pos: Arr, neg: Arr, force_n: float, mass: float) -> None:
        self.n = n = int(pos.shape[1])
        if pos.shape != (6, n) or neg.shape != (6, n):
            raise ValueError(f"Δv split: LUT rows of shape (6, n) expected, got {pos.shape} and {neg.shape}")
        self._pos = np.array(pos, dtype=float)
        self._neg = np.array(neg, dtype=float)
        self._force_n, self._mass = float(force_n), float(mass)
        self._in = np.zeros(6 + n)
        self.last_frac = np.zeros(n)
        self._att = np.zeros(n)
        self.split = np.zeros(2)
        self._bind()

    def __call__(self, force: Any, torque: Any, on_times: Any) -> tuple[int, Arr]:
        """(thrusters commanded on, the attitude fraction per thruster: a fresh array); ``split`` and
        ``last_frac`` updated in place."""
        b = self._in
        b[0:3], b[3:6], b[6:] = force, torque, on_times
        fired = self._lib.gxk_dv_split(self._in_at, self.n, self._pos_at, self._neg_at, self._force_n, self._mass,
                                       self.last_frac_at, self._att_at, self.split_at)
        return int(fired), self._att.copy()
