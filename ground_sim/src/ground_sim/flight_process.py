"""The flight process (``gnc_flight``) and ``candump -L`` as child processes of a HIL run.

``FlightProcess`` runs ``gnc_flight`` on this host's own SocketCAN interface. ``VmFlight`` runs
it inside the QEMU micro-VM (hil/vm/run.sh) behind the guest's CAN bridge (hil/vm/socketcand_bridge.c),
for hosts whose kernel has no CAN: the simulator stays here, native, and reaches the guest's
vcan0 through python-can's ``socketcand`` interface on a loopback TCP socket that QEMU serves.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path
from typing import IO, Any


class FlightProcessError(RuntimeError):
    pass


def _pump(stream: IO[str], sink: "queue.Queue[tuple[float, str]]") -> None:
    for line in stream:
        sink.put((time.monotonic(), line.rstrip("\n")))


def flight_args(binary: Path, channel: str, *, realtime: bool, period_s: float, start_mode: str,
                thrusters: str = "nonideal") -> list[str]:
    # The control period is the PWM period in lockstep too: --period sets the on-time scale and every
    # period-dependent GNC field (gnc_node_default_config_period), not only the real-time timer.
    # --thrusters: the valves the simulated vehicle has (the scenario's ideal:), so that the flight is
    # configured for them (gnc_node_config_set_thrusters).
    args = [str(binary), "--iface", channel, "--start-mode", start_mode, "--period", repr(period_s),
            "--thrusters", thrusters]
    return args + (["--realtime"] if realtime else ["--lockstep"])


class FlightProcess:
    """``gnc_flight`` on a SocketCAN interface; its stderr lines are kept, its stdout JSON summary parsed."""

    READY_MARK = "gnc_flight: ready"

    def __init__(self, binary: Path, channel: str, *, realtime: bool, period_s: float,
                 log_path: Path, start_mode: str = "init", ready_timeout_s: float = 30.0,
                 thrusters: str = "nonideal") -> None:
        self.args = flight_args(binary, channel, realtime=realtime, period_s=period_s, start_mode=start_mode,
                                thrusters=thrusters)
        self._spawn(self.args, log_path)
        self.ready_at = self._wait_for(self.READY_MARK, ready_timeout_s)

    def _spawn(self, cmd: list[str], log_path: Path, env: dict[str, str] | None = None,
               pass_fds: tuple[int, ...] = ()) -> None:
        self.log_path = log_path
        self._log = open(log_path, "w", encoding="utf-8")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1,
                                     env=env, pass_fds=pass_fds)
        self._err: queue.Queue[tuple[float, str]] = queue.Queue()
        self._out: queue.Queue[tuple[float, str]] = queue.Queue()
        assert self.proc.stderr is not None and self.proc.stdout is not None
        self._pumps = [threading.Thread(target=_pump, args=(self.proc.stderr, self._err), daemon=True),
                       threading.Thread(target=_pump, args=(self.proc.stdout, self._out), daemon=True)]
        for t in self._pumps:
            t.start()

    def _wait_for(self, mark: str, timeout_s: float) -> float:
        """Until a stderr line starts with ``mark``; returns when it was read (time.monotonic())."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            try:
                t, line = self._err.get(timeout=0.05)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            self._log.write(line + "\n")
            if line.startswith(mark):
                return t
        self._flush_err()
        rc = self.proc.poll()
        self.kill()
        # One line: the last thing the flight side said (its full output is in the log).
        lines = [ln for ln in self.log_path.read_text(encoding="utf-8", errors="replace").splitlines()
                 if ln.strip() and not ln.startswith(("exit status", "vm-build:"))]
        said = next((ln for ln in reversed(lines) if ln.startswith(("gnc_flight:", "socketcand_bridge:", "vm: error"))),
                    lines[-1] if lines else "no output")
        raise FlightProcessError(f"flight side {'exited with ' + str(rc) if rc is not None else 'not ready'}"
                                 f" before '{mark}': {said.strip()} (log: {self.log_path})")

    def _flush_err(self) -> None:
        while True:
            try:
                self._log.write(self._err.get_nowait()[1] + "\n")
            except queue.Empty:
                break

    def kill(self) -> None:
        """Stop at once (a failed start, an error on the host); the log is closed."""
        FlightProcess.stop(self, timeout_s=5.0)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout_s: float = 10.0) -> dict[str, Any]:
        """SIGTERM, wait, and return the process's JSON summary (empty if none)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for t in self._pumps:  # the last lines (EOF follows the exit)
            t.join(timeout=5.0)
        if self._log.closed:
            return {"exit_status": self.proc.returncode}
        self._flush_err()
        self._log.write(f"exit status {self.proc.returncode}\n")
        self._log.close()
        return self._summary()

    def _summary(self) -> dict[str, Any]:
        summary: dict[str, Any] = {}
        while True:
            try:
                line = self._out.get_nowait()[1]
            except queue.Empty:
                break
            line = line.strip()
            if line.startswith("{"):
                try:
                    summary = json.loads(line)
                except json.JSONDecodeError:
                    pass
        summary["exit_status"] = self.proc.returncode
        return summary


class VmFlight(FlightProcess):
    """``gnc_flight`` in the micro-VM, on the guest's vcan0, behind the guest's CAN bridge.

    The bridge's host end is a loopback TCP socket that this process binds and QEMU serves
    (``run.sh --port-tcp``): ``endpoint`` is its (host, port), for python-can's ``socketcand``
    interface. The bus log goes from the bridge to ``can_log`` on a second port (``--port-file``).
    ``batch_end_id``: the CAN ID that ends each batch the host sends (the ground's tick); the bridge
    puts a batch on the bus at once when it is complete (see hil/vm/socketcand_bridge.c for why).
    Start-up in two steps: the constructor returns once the VM is up and the bridge waits for the
    host; connect the bus, then ``wait_ready()`` (the bridge starts the flight once the host is in
    raw mode). Closing the host's bus stops the flight (the bridge sends it SIGTERM) and the VM
    powers off; ``stop()`` then collects the flight's summary. ``kill()`` stops the VM outright.
    """

    BRIDGE_MARK = "socketcand_bridge: waiting for the host"

    def __init__(self, binary: Path, channel: str, *, realtime: bool, period_s: float, log_path: Path,
                 can_log: Path, start_mode: str = "init", batch_end_id: int | None = None, thrusters: str = "nonideal",
                 boot_timeout_s: float = 300.0) -> None:
        from ground_sim.icd import repo_root

        repo = repo_root()
        bridge = Path(os.environ.get("VM_BUILD_DIR", repo / "build" / "vm")) / "socketcand_bridge"
        self.args = flight_args(binary, channel, realtime=realtime, period_s=period_s, start_mode=start_mode,
                                thrusters=thrusters)
        batch = ["--batch-end", f"{batch_end_id:X}"] if batch_end_id is not None else []
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            listener.bind(("127.0.0.1", 0))  # loopback only, a free port chosen by the kernel
            listener.listen(1)
            self.endpoint = ("127.0.0.1", int(listener.getsockname()[1]))
            fd = listener.fileno()
            cmd = [str(repo / "hil" / "vm" / "run.sh"), "--port-tcp", f"vm.can={fd}",
                   "--port-file", f"vm.canlog={can_log}", "--",
                   str(bridge), "--iface", channel, "--port", "vm.can", "--log-port", "vm.canlog", *batch,
                   "--", *self.args]
            env = dict(os.environ)
            env.setdefault("VM_SMP", "1")      # the flight and the bridge: one vCPU is faster under TCG
            env.setdefault("VM_MEM", "512")
            env.setdefault("VM_NO_IMAGES", "1")  # no Python in the guest
            env["VM_BOOT_TIMEOUT"] = str(int(boot_timeout_s))
            self._spawn(cmd, log_path, env=env, pass_fds=(fd,))
        finally:
            listener.close()  # QEMU holds its own copy
        self.bridge_at = self._wait_for(self.BRIDGE_MARK, boot_timeout_s + 30.0)
        self.ready_at = float("nan")

    def wait_ready(self, timeout_s: float = 60.0) -> float:
        """After the host's bus is open: until the flight is ready; returns when (time.monotonic())."""
        self.ready_at = self._wait_for(self.READY_MARK, timeout_s)
        return self.ready_at

    def stop(self, timeout_s: float = 60.0) -> dict[str, Any]:
        """Wait for the VM to finish (the host's bus must be closed first); its flight summary."""
        try:
            self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            pass
        return super().stop(timeout_s=10.0)  # SIGTERM to run.sh stops QEMU, if it still runs


class ExternalFlight:
    """A flight computer the ground does not start (``--flight external``): already on the bus, e.g. a
    board on ``can0``. Nothing to start, wait for or stop; its own counters come over the bus
    (GNC_TLM_RX, GNC_TLM_TIMING)."""

    def __init__(self) -> None:
        self.ready_at = time.monotonic()

    def alive(self) -> bool:
        return True

    def stop(self) -> dict[str, Any]:
        return {}

    def kill(self) -> None:
        pass


class CanDump:
    """``candump -L <channel>`` writing the bus log of the run."""

    def __init__(self, channel: str, path: Path) -> None:
        self._file = open(path, "w", encoding="ascii")
        self.proc = subprocess.Popen(["candump", "-L", channel], stdout=self._file, stderr=subprocess.PIPE)
        time.sleep(0.2)  # let it bind before the first frame
        if self.proc.poll() is not None:
            err = self.proc.stderr.read().decode(errors="replace") if self.proc.stderr else ""
            raise FlightProcessError(f"candump failed on {channel}: {err.strip()}")

    def stop(self) -> None:
        time.sleep(0.2)  # the last frames reach candump's socket before it closes
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
