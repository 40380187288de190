"""The flight process (``gnc_flight``) and ``candump -L`` as child processes of a HIL run."""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import IO, Any


class FlightProcessError(RuntimeError):
    pass


def _pump(stream: IO[str], sink: "queue.Queue[str]") -> None:
    for line in stream:
        sink.put(line.rstrip("\n"))


class FlightProcess:
    """``gnc_flight`` on a SocketCAN interface; its stderr lines are kept, its stdout JSON summary parsed."""

    READY_MARK = "ready"

    def __init__(self, binary: Path, channel: str, *, realtime: bool, period_s: float,
                 log_path: Path, start_mode: str = "init", ready_timeout_s: float = 30.0) -> None:
        # The control period is the PWM period in lockstep too: --period sets the on-time scale and every
        # period-dependent GNC field (gnc_node_default_config_period), not only the real-time timer.
        args = [str(binary), "--iface", channel, "--start-mode", start_mode, "--period", repr(period_s)]
        args += ["--realtime"] if realtime else ["--lockstep"]
        self.args = args
        self.log_path = log_path
        self._log = open(log_path, "w", encoding="utf-8")
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1)
        self._err: queue.Queue[str] = queue.Queue()
        self._out: queue.Queue[str] = queue.Queue()
        assert self.proc.stderr is not None and self.proc.stdout is not None
        threading.Thread(target=_pump, args=(self.proc.stderr, self._err), daemon=True).start()
        threading.Thread(target=_pump, args=(self.proc.stdout, self._out), daemon=True).start()
        self._wait_ready(ready_timeout_s)

    def _wait_ready(self, timeout_s: float) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            try:
                line = self._err.get(timeout=0.05)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            self._log.write(line + "\n")
            if self.READY_MARK in line:
                return
        self._flush_err()
        rc = self.proc.poll()
        self.stop()
        tail = self.log_path.read_text(encoding="utf-8", errors="replace")[-800:]
        raise FlightProcessError(f"flight process {'exited with ' + str(rc) if rc is not None else 'not ready'}"
                                 f" ({' '.join(self.args)}): {tail.strip()}")

    def _flush_err(self) -> None:
        while True:
            try:
                self._log.write(self._err.get_nowait() + "\n")
            except queue.Empty:
                break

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
        time.sleep(0.05)
        self._flush_err()
        self._log.write(f"exit status {self.proc.returncode}\n")
        self._log.close()
        summary: dict[str, Any] = {}
        while True:
            try:
                line = self._out.get_nowait()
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
