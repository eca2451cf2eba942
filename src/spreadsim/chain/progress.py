"""The terminal's one progress line for a whole ``spreadsim run`` (:class:`ProgressDisplay`).

It runs in the process of the chain, beside the stages: a stage reports its progress
through :meth:`ProgressDisplay.update` from whatever thread it computes in, and on a
terminal a thread of the display's own redraws the line, so that the elapsed time and the
ETA move on while a solver is silent.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from typing import TextIO

__all__ = ["ProgressDisplay", "format_seconds"]


def format_seconds(seconds: float | None) -> str:
    """A duration as the progress line shows it: ``"42 s"``, ``"3 min 07 s"``, ``"1 h 05 min"``.

    Parameters
    ----------
    seconds
        The duration [s]; ``None`` (not known) gives ``"?"``, a negative one ``"0 s"``.

    Returns
    -------
    str
        The duration, rounded to what a reader of a progress line needs.
    """
    if seconds is None:
        return "?"
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    m, s = divmod(int(round(seconds)), 60)
    if m < 60:
        return f"{m} min {s:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


class ProgressDisplay:
    """One progress line for the whole chain: stage, its progress, elapsed time and ETA.

    On a terminal the line is redrawn twice a second; otherwise (logs, CI) a line is
    printed when a stage starts and ends, and at most every ``interval`` seconds between.

    Parameters
    ----------
    stream
        Where to write (the terminal's stderr).
    estimates
        Expected wall time [s] of each stage that will run, for the ETA.
    tty
        Redraw in place; default: ``stream.isatty()``.
    """

    def __init__(
        self, stream: TextIO, estimates: Mapping[str, float], tty: bool | None = None, interval: float = 15.0
    ) -> None:
        self.stream = stream
        self.estimates = dict(estimates)
        self.tty = bool(stream.isatty()) if tty is None else tty
        self.interval = interval
        self._lock = threading.Lock()
        self._stage: str | None = None
        self._label = ""
        self._t_stage = 0.0
        self._t_chain = time.perf_counter()
        self._done: tuple[float, float, str] | None = None
        self._remaining: list[str] = list(estimates)
        self._last_print = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # ---------------------------------------------------------------- public
    def start_stage(self, name: str, label: str) -> None:
        """A stage begins (``label``: e.g. ``"[3/6] slosh"``)."""
        with self._lock:
            self._stage, self._label, self._done = name, label, None
            self._t_stage = time.perf_counter()
        self._write(self._line(), final=not self.tty)
        if self.tty and self._thread is None:
            self._thread = threading.Thread(target=self._tick, name="spreadsim-progress", daemon=True)
            self._thread.start()

    def update(self, done: float, total: float, unit: str) -> None:
        """Progress of the running stage (thread-safe, cheap; the stage may call it often)."""
        with self._lock:
            self._done = (done, total, unit)
        if not self.tty and time.perf_counter() - self._last_print >= self.interval:
            self._write(self._line(), final=True)

    def end_stage(self, text: str) -> None:
        """The running stage ended; ``text`` is its final line."""
        with self._lock:
            if self._stage in self._remaining:
                self._remaining.remove(self._stage)
            self._stage = None
        self._write(text, final=True)

    def message(self, text: str) -> None:
        """A line outside any stage (cache hits, skips)."""
        self._write(text, final=True)

    def close(self) -> None:
        """Stop redrawing."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
            self._thread = None

    def eta(self) -> tuple[float | None, float | None]:
        """Estimated remaining time of the running stage and of the whole chain [s]."""
        with self._lock:
            return self._eta_locked()

    # ---------------------------------------------------------------- internals
    def _eta_locked(self) -> tuple[float | None, float | None]:
        elapsed = time.perf_counter() - self._t_stage
        stage_left: float | None = None
        if self._stage is not None:
            frac = None
            if self._done is not None and self._done[1] > 0:
                frac = min(1.0, max(0.0, self._done[0] / self._done[1]))
            expected = self.estimates.get(self._stage)
            if frac is not None and frac > 0.02:
                stage_left = elapsed * (1.0 - frac) / frac
            elif expected is not None:
                stage_left = max(expected - elapsed, 0.1 * expected)
        later = [self.estimates.get(n) for n in self._remaining if n != self._stage]
        if stage_left is None or any(v is None for v in later):
            return stage_left, None
        return stage_left, stage_left + sum(v for v in later if v is not None)

    def _line(self) -> str:
        with self._lock:
            if self._stage is None:
                return ""
            parts = [self._label]
            if self._done is not None:
                done, total, unit = self._done
                pct = 100.0 * done / total if total > 0 else 0.0
                parts.append(f"{done:.4g}/{total:.4g} {unit} ({pct:.0f} %)")
            parts.append(f"{format_seconds(time.perf_counter() - self._t_stage)} elapsed")
            stage_left, total_left = self._eta_locked()
            parts.append(f"ETA stage {format_seconds(stage_left)}, chain {format_seconds(total_left)}")
            return "  ".join(parts)

    def _write(self, text: str, final: bool) -> None:
        with self._lock:
            self._last_print = time.perf_counter()
            if self.tty:
                self.stream.write("\r\x1b[2K" + text + ("\n" if final else ""))
            elif text:
                self.stream.write(text + "\n")
            self.stream.flush()

    def _tick(self) -> None:
        while not self._stop.wait(0.5):
            if self._stage is not None:
                self._write(self._line(), final=False)
