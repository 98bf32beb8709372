"""The command line's progress bars on stderr (tqdm): movements (or samples) done of all, and
failed. The library never draws them; it calls the ``progress`` callbacks the command line
gives it."""

from __future__ import annotations

import sys
from typing import Callable


def movement_bar(total: int, label: str | None = None,
                 unit: str = "movement") -> tuple[object, Callable]:
    """A tqdm bar and the ``progress(done, total, failed)`` callback that moves it."""
    from tqdm import tqdm

    # no monitor thread: a run's pool forked after the bar appeared forks a process of one
    # thread (envelope.explore.run.START_METHOD); the bar is refreshed at every update anyway
    tqdm.monitor_interval = 0
    bar = tqdm(total=total, desc=label, unit=unit, dynamic_ncols=True, file=sys.stderr)

    def update(done: int, total_: int, failed: int) -> None:
        bar.total = total_  # refinement rounds add directions
        bar.n = done
        bar.set_postfix(failed=failed, refresh=False)
        bar.refresh()

    return bar, update


class Bars:
    """One bar at a time for a job of several phases or runs: :meth:`update` with a new label
    closes the bar before and opens the next."""

    def __init__(self) -> None:
        self._label: str | None = None
        self._bar = None
        self._update: Callable | None = None

    def update(self, label: str, done: int, total: int, failed: int,
               unit: str = "movement") -> None:
        if label != self._label:
            self.close()
            self._label = label
            self._bar, self._update = movement_bar(total, label, unit)
        self._update(done, total, failed)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
