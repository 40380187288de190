"""``can.log`` in ``candump -L`` format, written from the frame bytes the ground exchanges.

In SIL there is no bus, but the ground and the in-process flight core exchange exactly the frames HIL puts
on the bus; :class:`LoggedSilLink` writes them as ``candump -L`` would (``(time) channel ID#DATA``), so
``cantools decode icd/gnc_icd.dbc < can.log`` reads a SIL run like a HIL one. Lines are buffered and written
in batches; the file is complete once the link is closed.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from ground_sim.link import Frame, SilLink

SIL_CHANNEL = "sil"


class CanLog:
    """Appends frames to a candump -L file; flush every ``batch`` lines."""

    def __init__(self, path: Path, channel: str, batch: int = 2048) -> None:
        self.path = path
        self._file: TextIO = open(path, "w", encoding="ascii", newline="\n")
        self._channel = channel
        self._lines: list[str] = []     # lines, or blocks of lines (add_text)
        self._pending = 0               # frames in _lines
        self._batch = batch
        self.frames = 0
        self._ids: dict[int, str] = {}   # frame ID -> "ID#" as candump writes it

    def head(self, stamp: float) -> str:
        """What every line of frames stamped ``stamp`` starts with."""
        return f"({stamp:.6f}) {self._channel} "

    def add(self, stamp: float, frames: Sequence[Frame]) -> None:
        head = self.head(stamp)
        ids = self._ids
        for fid, data in frames:
            if fid not in ids:
                ids[fid] = f"{fid:03X}#"
            self._lines.append(f"{head}{ids[fid]}{data.hex().upper()}\n")
        self.frames += len(frames)
        self._pending += len(frames)
        if self._pending >= self._batch:
            self.flush()

    def add_text(self, text: str, frames: int) -> None:
        """Lines already formatted (``head`` + ``ID#DATA``, newline-terminated), ``frames`` of them."""
        self._lines.append(text)
        self._pending += frames
        self.frames += frames
        if self._pending >= self._batch:
            self.flush()

    def flush(self) -> None:
        if self._lines and not self._file.closed:
            self._file.write("".join(self._lines))
            self._file.flush()
        self._lines.clear()
        self._pending = 0

    def close(self) -> None:
        self.flush()
        self._file.close()

    def __enter__(self) -> CanLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LoggedSilLink(SilLink):
    """The in-process flight core, with every frame sent and received written to a :class:`CanLog`."""

    def __init__(self, library: Path, start_mode: str, period_s: float, log_path: Path,
                 thrusters: str = "nonideal") -> None:
        super().__init__(library, start_mode, period_s, thrusters)
        self.canlog = CanLog(log_path, SIL_CHANNEL)
        self._stamp = time.time()
        self._received: list[Frame] = []   # received since the last send, logged before the next one

    def _log_received(self) -> None:
        if self._received:
            self.canlog.add(self._stamp, self._received)
            self._received.clear()

    def send(self, frames: Sequence[Frame]) -> None:
        self._log_received()   # the same lines in the same order as logging each frame on receipt
        self._stamp = time.time()
        self.canlog.add(self._stamp, frames)
        super().send(frames)

    def recv(self, timeout_s: float) -> Frame | None:
        frame = super().recv(timeout_s)
        if frame is not None:
            self._received.append(frame)
        return frame

    def drain(self) -> list[Frame]:
        frames = super().drain()
        self._received.extend(frames)
        return frames

    def unread(self, frames: Sequence[Frame]) -> None:
        super().unread(frames)
        if frames:
            del self._received[-len(frames):]

    def close(self) -> None:
        self._log_received()
        super().close()
        self.canlog.close()
