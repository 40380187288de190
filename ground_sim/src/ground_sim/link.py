"""Links between the ground simulator and the flight code.

Both links move the same raw frame bytes; only the transport differs:

* ``SocketCanLink``: a real SocketCAN interface through python-can (HIL): this host's own
  (``socketcan``), or the micro-VM's, reached over the guest's bridge (``socketcand``).
* ``SilLink``: the flight core as a shared library, called in-process with ctypes
  (SIL: no bus; runs say so in their ``mode``).

The runner talks to either through ``send`` and ``recv``.
"""

from __future__ import annotations

import collections
import ctypes
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import can

from ground_sim.icd import MODES

Frame = tuple[int, bytes]

#: Frames from the flight side: IDs 0x200..0x2FF (kernel filter on the ground's socket).
FLIGHT_FILTER = [{"can_id": 0x200, "can_mask": 0x700, "extended": False}]
GNC_RX_TICK = 1  # gnc_rx_result_t (flight_sw/include/gnc/rx.h): a valid tick, a cycle is due
START_MODES = {"init": MODES["INIT"], "final": MODES["FINAL"]}  # GNC_STATUS.mode values the node can start in


class Link(Protocol):
    mode: str
    tx: int
    rx: int

    def send(self, frames: Sequence[Frame]) -> None: ...

    def recv(self, timeout_s: float) -> Frame | None: ...

    def close(self) -> None: ...


class SocketCanLink:
    """python-can bus on a real (v)CAN interface.

    ``socketcand=None``: the interface is this host's (``socketcan``). ``socketcand=(host, port)``:
    it is served by a socketcand-protocol server there (the micro-VM's CAN bridge, hil/vm/socketcand_bridge.c);
    the flight filter is then applied by python-can on this side.
    """

    def __init__(self, channel: str, mode: str, socketcand: tuple[str, int] | None = None,
                 connect: bool = True) -> None:
        self.mode = mode
        self.channel = channel
        self.socketcand = socketcand
        self.tx = 0
        self.rx = 0
        self._closed = False
        self.bus: can.BusABC | None = None
        if connect:
            self.open()

    def open(self) -> None:
        """Open the bus (``connect=False`` defers it: the VM's flight starts once the bus is open)."""
        if self.bus is not None:
            return
        if self.socketcand is None:
            self.bus = can.Bus(interface="socketcan", channel=self.channel, can_filters=FLIGHT_FILTER,
                               receive_own_messages=False)
        else:
            # tcp_tune: TCP_NODELAY. Without it Nagle holds a cycle's later frames until the first is
            # acknowledged, and the receiver delays that ACK: tens of ms per lockstep cycle.
            host, port = self.socketcand
            self.bus = can.Bus(interface="socketcand", channel=self.channel, host=host, port=port,
                               tcp_tune=True, can_filters=FLIGHT_FILTER)

    def send(self, frames: Sequence[Frame]) -> None:
        assert self.bus is not None, "SocketCanLink.open() first"
        for fid, data in frames:
            self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))
            self.tx += 1

    def recv(self, timeout_s: float) -> Frame | None:
        assert self.bus is not None, "SocketCanLink.open() first"
        msg = self.bus.recv(timeout=max(timeout_s, 0.0))
        if msg is None:
            return None
        self.rx += 1
        return int(msg.arbitration_id), bytes(msg.data)

    def close(self) -> None:
        if not self._closed:  # idempotent: the VM transport closes the bus before stopping the flight
            self._closed = True
            if self.bus is not None:
                self.bus.shutdown()


class _GncFrame(ctypes.Structure):
    _fields_ = [("id", ctypes.c_uint32), ("dlc", ctypes.c_uint8), ("data", ctypes.c_uint8 * 8)]


#: _GncFrame as bytes (native layout of gnc_frame_t: checked against ctypes' own at import)
_OUT_LAYOUT = struct.Struct(f"=IB8s{ctypes.sizeof(_GncFrame) - 13}x")
_IN_LAYOUT = struct.Struct("=IB8s")
assert (_OUT_LAYOUT.size == ctypes.sizeof(_GncFrame) and _GncFrame.dlc.offset == 4
        and _GncFrame.data.offset == 5), "gnc_frame_t layout"


class _GncAllocConfig(ctypes.Structure):
    """gnc_alloc_config_t (flight_sw/include/gnc/alloc.h)."""

    _fields_ = [("pwm_period_s", ctypes.c_double), ("min_on_s", ctypes.c_double)]




#: gnc_thrusters_t (flight_sw/include/gnc/alloc.h): the valve models the flight can be configured for.
THRUSTER_MODELS = {"nonideal": 0, "ideal": 1}


class SilLink:
    """The flight core in-process: the same frames, no bus.

    The node is configured for the scenario's control period with ``gnc_node_default_config_period``
    (the control period is the PWM period: on-times, attitude and guidance dt all follow it), as
    ``gnc_flight --period`` does in HIL. Each SilLink holds one node for the life of the process's
    static SuiteSparse arena (a few nodes per process, gnc/node.h): run many SIL runs in separate
    processes (``ground-sim compare`` does).
    """

    OUT_CAP = 64

    def __init__(self, library: Path, start_mode: str = "init", period_s: float = 0.5,
                 thrusters: str = "nonideal") -> None:
        if thrusters not in THRUSTER_MODELS:
            raise ValueError(f"thrusters: expected one of {sorted(THRUSTER_MODELS)}, got {thrusters!r}")
        self.mode = "sil"
        self.tx = 0
        self.rx = 0
        lib = ctypes.CDLL(str(library))
        lib.gnc_node_sizeof.restype = ctypes.c_size_t
        lib.gnc_node_sizeof.argtypes = []
        lib.gnc_node_config_sizeof.restype = ctypes.c_size_t
        lib.gnc_node_config_sizeof.argtypes = []
        lib.gnc_node_default_config_period.restype = ctypes.c_bool
        lib.gnc_node_default_config_period.argtypes = [ctypes.c_void_p, ctypes.c_double]
        lib.gnc_node_config_set_thrusters.restype = ctypes.c_bool
        lib.gnc_node_config_set_thrusters.argtypes = [ctypes.c_void_p, ctypes.c_uint32]
        lib.gnc_node_thrusters.restype = ctypes.c_uint32
        lib.gnc_node_thrusters.argtypes = [ctypes.c_void_p]
        lib.gnc_node_init.restype = ctypes.c_bool
        lib.gnc_node_init.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        lib.gnc_node_receive.restype = ctypes.c_int
        lib.gnc_node_receive.argtypes = [ctypes.c_void_p, ctypes.POINTER(_GncFrame)]
        lib.gnc_node_cycle.restype = ctypes.c_size_t
        lib.gnc_node_cycle.argtypes = [ctypes.c_void_p, ctypes.POINTER(_GncFrame), ctypes.c_size_t]
        lib.gnc_node_alloc_config.restype = ctypes.POINTER(_GncAllocConfig)
        lib.gnc_node_alloc_config.argtypes = [ctypes.c_void_p]
        self._lib = lib
        self._node = ctypes.create_string_buffer(int(lib.gnc_node_sizeof()))
        cfg = ctypes.create_string_buffer(int(lib.gnc_node_config_sizeof()))
        if not lib.gnc_node_default_config_period(cfg, float(period_s)):
            raise RuntimeError(f"{library}: no node configuration for a control period of {period_s!r} s "
                               "(gnc_node_default_config_period: 0.05 s .. 1 s)")
        # The valves the simulated vehicle has (the scenario's ideal:), as gnc_flight --thrusters.
        if not lib.gnc_node_config_set_thrusters(cfg, THRUSTER_MODELS[thrusters]):
            raise RuntimeError(f"{library}: gnc_node_config_set_thrusters refused {thrusters!r}")
        self._cfg, self._start_mode = cfg, START_MODES[start_mode]   # kept for restart()
        if not lib.gnc_node_init(self._node, cfg):
            raise RuntimeError(f"{library}: gnc_node_init rejected its configuration (period {period_s!r} s)")
        alloc = lib.gnc_node_alloc_config(self._node).contents
        #: What the node really runs with (the summary reports it as ``flight_period_s``).
        self.period_s = float(alloc.pwm_period_s)
        self.min_on_s = float(alloc.min_on_s)
        code = int(lib.gnc_node_thrusters(self._node))
        self.thrusters = next(k for k, v in THRUSTER_MODELS.items() if v == code)
        lib.gnc_node_set_start_mode.restype = ctypes.c_bool
        lib.gnc_node_set_start_mode.argtypes = [ctypes.c_void_p, ctypes.c_uint8]
        if not lib.gnc_node_set_start_mode(self._node, START_MODES[start_mode]):
            raise RuntimeError(f"{library}: start mode {start_mode!r} refused")
        self._out = (_GncFrame * self.OUT_CAP)()
        self._queue: collections.deque[Frame] = collections.deque()
        # Preallocated per-frame argument and bound entry points: ctypes' per-call conversions (a new
        # structure and array per frame, attribute lookups) cost more than the flight's own receive.
        self._in = _GncFrame()
        self._in_ref = ctypes.byref(self._in)
        self._in_bytes = memoryview(self._in).cast("B")
        self._receive = lib.gnc_node_receive
        self._cycle = lib.gnc_node_cycle
        self._out_addr = ctypes.addressof(self._out)

    def entry_points(self) -> tuple[int, int, int]:
        """The node's address and those of gnc_node_receive and gnc_node_cycle (ground_sim.exchange calls
        them from C)."""
        fn = ctypes.c_void_p
        return (ctypes.addressof(self._node), int(ctypes.cast(self._receive, fn).value or 0),
                int(ctypes.cast(self._cycle, fn).value or 0))

    def fdir_margins(self) -> dict[str, float]:
        """The flight FDIR's margins to its thresholds and its residual energy against the noise model
        (``gnc_node_fdir_margins``; SIL only: not telemetry)."""
        lib = self._lib
        lib.gnc_node_fdir_margins.restype = ctypes.c_size_t
        lib.gnc_node_fdir_margins.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.c_size_t]
        buf = (ctypes.c_double * 5)()
        if int(lib.gnc_node_fdir_margins(self._node, buf, 5)) != 5:
            raise RuntimeError("gnc_node_fdir_margins wrote no margins")
        return {"max_stuck_on_stat": buf[0], "max_cusum": buf[1], "max_window_stat": buf[2],
                "residual_energy_per_axis": buf[3], "residuals": int(buf[4])}

    def restart(self) -> None:
        """Re-initialise the node as at start (a flight restart: fault injection); pending output is lost."""
        if not (self._lib.gnc_node_init(self._node, self._cfg)
                and self._lib.gnc_node_set_start_mode(self._node, self._start_mode)):
            raise RuntimeError("gnc_node_init refused to re-initialise the node")
        self._queue.clear()

    def send(self, frames: Sequence[Frame]) -> None:
        ref, buf, node, pack = self._in_ref, self._in_bytes, self._node, _IN_LAYOUT.pack_into
        for fid, data in frames:
            pack(buf, 0, fid, len(data) & 0xFF, data)   # id, dlc, data zero-padded to 8 bytes
            self.tx += 1
            if self._receive(node, ref) == GNC_RX_TICK:
                # The flight process runs one cycle per accepted tick; so does SIL.
                n = int(self._cycle(node, self._out, self.OUT_CAP))
                # all output frames read in one copy of the array (gnc_frame_t: id, dlc, data[8])
                raw = ctypes.string_at(self._out_addr, n * ctypes.sizeof(_GncFrame))
                self._queue.extend((fid_out, payload[:dlc])
                                   for fid_out, dlc, payload in _OUT_LAYOUT.iter_unpack(raw))

    def recv(self, timeout_s: float) -> Frame | None:
        if not self._queue:
            return None
        self.rx += 1
        return self._queue.popleft()

    def drain(self) -> list[Frame]:
        """Every frame waiting, as ``recv`` would return them one by one (in SIL no more can come)."""
        frames = list(self._queue)
        self._queue.clear()
        self.rx += len(frames)
        return frames

    def unread(self, frames: Sequence[Frame]) -> None:
        """Put the tail of a ``drain`` back, unreceived (the next ``recv`` or ``drain`` returns it first)."""
        self._queue.extendleft(reversed(frames))
        self.rx -= len(frames)

    def close(self) -> None:
        self._queue.clear()
