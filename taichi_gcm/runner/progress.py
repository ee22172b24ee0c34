"""Progress of a run, fitted to where it goes.

* stderr is a terminal: a live tqdm bar (percent of the run's cap: the larger of axial
  strain over the strain cap and loading steps over the step cap; a run usually stops
  post-peak before it) with the current step, strain, stress and cracks after it;
* stderr is a file, a pipe or a notebook: a plain line every ``INTERVAL_S`` seconds or
  at every ``STEP_PERCENT`` % of the cap, whichever comes first, and no carriage return
  or escape code;
* ``RUN_DIR/run.log``: the same plain lines, each with the time of day, between a start
  and an end line; written whether or not progress is shown, flushed at every line.
"""
from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

INTERVAL_S = 10.0           # plain lines: at most this long apart while the run advances
STEP_PERCENT = 10           # ... and one at each multiple of this percentage of the cap
TTY_REFRESH_S = 0.5


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def _columns(stream) -> int:
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, ValueError, OSError):
        return 0


def clock(seconds: float) -> str:
    s = int(max(seconds, 0.0))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Progress:
    """The progress of one run: a bar or plain lines on ``stream`` (default stderr) when
    ``enabled``, and plain lines in ``log_path`` (appended to with ``append``, for a
    resumed run). ``offset_s``: run time before this segment (a resume)."""

    def __init__(self, label: str, enabled: bool = True, stream=None, log_path: Path | None = None,
                 append: bool = False, interval_s: float = INTERVAL_S):
        self.label, self.interval_s, self.offset_s = label, interval_s, 0.0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.tty = enabled and _isatty(self.stream)
        self._bar = None
        self._log = open(log_path, "a" if append else "w", encoding="utf-8") if log_path is not None else None
        self._t0 = time.time()
        self._last_line, self._last_bucket, self._last_tty = -math.inf, -1, -math.inf
        self._pending = None                    # the newest text not yet written as a plain line

    # -- the three kinds of output ----------------------------------------------
    def log(self, text: str) -> None:
        """A line in run.log only (start, end, notes)."""
        if self._log is not None:
            self._log.write(f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} {text}\n")
            self._log.flush()

    def _line(self, text: str, fraction: float | None) -> None:
        pct = "" if fraction is None else f"{100 * min(fraction, 1.0):.0f}% of cap  "
        line = f"[{self.label} {clock(self.offset_s + time.time() - self._t0)}] {pct}{text}"
        self.log(line)
        if self.enabled and not self.tty:
            self.stream.write(line + "\n")
            self.stream.flush()
        self._pending = None

    def _tty(self, text: str, fraction: float | None, force: bool) -> None:
        now = time.time()
        if not force and now - self._last_tty < TTY_REFRESH_S:
            return
        self._last_tty = now
        if self._bar is None:
            from tqdm import tqdm
            sized = _columns(self.stream) > 0           # a terminal that reports no width gets 120
            self._bar = tqdm(total=100, desc=f"[{self.label}]", file=self.stream, dynamic_ncols=sized,
                             ncols=None if sized else 120, leave=True,
                             bar_format="{desc} {percentage:3.0f}%|{bar:24}| {elapsed}<{remaining}{postfix}")
        self._bar.set_postfix_str(text, refresh=False)
        pct = None if fraction is None else 100.0 * min(max(fraction, 0.0), 1.0)
        if pct is not None and pct > self._bar.n:
            self._bar.update(pct - self._bar.n)
        self._bar.refresh()

    # -- what the protocol calls ------------------------------------------------
    def start(self, text: str) -> None:
        self.log(f"start {text}")

    def show(self, text: str, fraction: float | None = None, force: bool = False) -> None:
        """The run's state now; ``fraction`` of its cap done (None: unknown, e.g. the
        isotropic phase)."""
        if self.tty:
            self._tty(text, fraction, force)
        bucket = self._last_bucket if fraction is None else int(100 * min(fraction, 1.0) // STEP_PERCENT)
        now = time.time()
        if force or bucket > self._last_bucket or now - self._last_line >= self.interval_s:
            self._last_line, self._last_bucket = now, max(bucket, self._last_bucket)
            self._line(text, fraction)
        else:
            self._pending = (text, fraction)

    def done(self, end: str) -> None:
        """The last state as a plain line (if not written yet), close the bar, the end
        line in run.log."""
        if self._pending is not None:
            self._line(*self._pending)
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self.log(f"end {end}")
        if self._log is not None:
            self._log.close()
            self._log = None
