"""Plausible time stamps for the cell's streams: no single sample can poison a stream.

A stream's stamps must increase. A sample stamped before the previous one, or implausibly far after
it, is dropped and counted without becoming the reference, so one sample stamped in the far future
(or past) costs that sample only. A stream that really restarts (a replayed bag, a new publisher with
another clock) is followed again once `rebase_after` consecutive samples agree among themselves.
"""
from __future__ import annotations

import math


class StampGuard:
    """Checks the stamps of one stream [s].

    Args:
        max_jump_s: the largest plausible step from one sample to the next [s].
        rebase_after: consecutive out-of-line samples, in order among themselves, after which they
            are taken as the stream's new time line.
    """

    def __init__(self, max_jump_s: float, rebase_after: int = 10) -> None:
        if not (math.isfinite(max_jump_s) and max_jump_s > 0):
            raise ValueError(f"max_jump_s must be > 0 [s], got {max_jump_s}")
        self.max_jump_s = max_jump_s
        self.rebase_after = rebase_after
        self.dropped = 0
        self.rebased = 0
        self._ref: float | None = None
        self._run_last: float | None = None
        self._run_n = 0

    def _follows(self, last: float, t: float) -> bool:
        return last < t <= last + self.max_jump_s

    def check(self, t: float) -> str:
        """'' when the sample stamped t [s] is in line (it becomes the reference), else why it is
        dropped. A rebase (the stream restarted) also returns '' (see `rebased`)."""
        if not math.isfinite(t):
            self.dropped += 1
            return f"stamp {t} s is not finite"
        if self._ref is None or self._follows(self._ref, t):
            self._ref, self._run_last, self._run_n = t, None, 0
            return ""
        self._run_n = self._run_n + 1 if self._run_last is not None and self._follows(self._run_last, t) else 1
        self._run_last = t
        if self._run_n >= self.rebase_after:
            self._ref, self._run_last, self._run_n = t, None, 0
            self.rebased += 1
            return ""
        self.dropped += 1
        relation = "not after" if t <= self._ref else f"more than {self.max_jump_s:g} s after"
        return f"stamp {t:.6f} s is {relation} the previous {self._ref:.6f} s; sample dropped"
