"""The progress display of ``casimir.run``: a tqdm bar when tqdm is installed,
else one line on stderr, updated in place."""

from __future__ import annotations

import math
import sys
import time
from typing import Any


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    s = int(seconds)
    h, m = divmod(s // 60, 60)
    return f"{h}:{m:02d}:{s % 60:02d}" if h else f"{m:02d}:{s % 60:02d}"


class Display:
    """Shows simulated time done of the time planned (t0), the collision
    rate and the time left."""

    def __init__(self, planned_t0: float, label: str):
        self.planned = planned_t0
        self.label = label
        self.bar: Any = None
        self.last = 0.0
        self.width = 0
        try:
            from tqdm.auto import tqdm  # type: ignore[import-untyped]
        except ImportError:
            self.tty = sys.stderr.isatty()
            return
        self.bar = tqdm(
            total=round(planned_t0, 2),
            desc=label,
            unit="t0",
            unit_scale=False,
            dynamic_ncols=True,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} t0 [{elapsed}<{remaining}{postfix}]",
        )

    def update(self, t0_done: float, collisions: int, elapsed: float) -> None:
        rate = collisions / max(elapsed, 1e-9)
        if self.bar is not None:
            step = round(min(t0_done, self.planned), 2) - self.bar.n
            self.bar.set_postfix_str(f"{rate:.2e} collisions/s", refresh=False)
            if step > 0:
                self.bar.update(step)
            else:
                self.bar.refresh()
            return
        now = time.monotonic()
        if now - self.last < (0.25 if self.tty else 10.0):
            return
        self.last = now
        frac = t0_done / self.planned if self.planned > 0 else 1.0
        left = elapsed * (1 - frac) / frac if frac > 0 else float("inf")
        line = (
            f"{self.label}: {100 * frac:5.1f}%  t = {t0_done:.1f}/{self.planned:.1f} t0  "
            f"{rate:.2e} collisions/s  elapsed {_clock(elapsed)}  left {_clock(left)}"
        )
        if self.tty:
            pad = max(self.width - len(line), 0)
            sys.stderr.write("\r" + line + " " * pad)
            self.width = len(line)
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.tty and self.width:
            sys.stderr.write("\r" + " " * self.width + "\r")
            sys.stderr.flush()
