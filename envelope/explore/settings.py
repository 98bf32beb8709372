"""The settings of an envelope run besides its config, their limits, and the run key that
names one run (the sha256 of config and settings together)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..config.parameters import JawConfig, config_hash
from ..config.schema import MAX_DURATION_S


MAX_DIRECTIONS = 100_000  # 100 minutes of movements on two cores; envelopes converge at 400


MAX_GOAL_DISTANCE_MM = 1000.0  # goals only give a direction; 60 mm is past every border


MAX_REFINE_TOLERANCE_MM = 100.0  # the envelope spans ~50 mm: beyond, any round converges


class RunError(RuntimeError):
    """A run that cannot start or continue (bad settings, mismatching results folder)."""


@dataclass(frozen=True)
class RunSettings:
    """Settings of an envelope run (besides the config): the first sphere of ``directions``
    and a circle of ``midline_directions`` in the midsagittal plane (the sagittal borders of a
    symmetric jaw are reached by exactly symmetric goals: straight down and 20-25 degrees
    behind it the default jaw opens 2-4 mm wider than 3 degrees to the side), then refinement
    rounds (:mod:`envelope.explore.refine`) until the envelope changes by less than
    ``refine_tolerance_mm`` (0: no refinement) or the budget is spent."""

    directions: int = 400
    goal_distance_mm: float = 60.0
    duration_s: float = 0.5
    refine_tolerance_mm: float = 0.5
    refine_budget: int | None = None  # None: what keeps the run within 1.5 x directions
    midline_directions: int = 72

    @property
    def budget(self) -> int:
        """The refinement budget: directions at most added to the first set; by default what
        keeps the whole run within 1.5 times ``directions``."""
        if self.refine_budget is not None:
            return self.refine_budget
        return max(0, self.directions // 2 - self.midline_directions)

    @property
    def most_directions(self) -> int:
        """The most directions the run can have (ids 0 to this less one): the first set and,
        when it refines, its budget."""
        refined = self.budget if self.refine_tolerance_mm > 0 else 0
        return self.directions + self.midline_directions + refined

    def validate(self) -> None:
        if not isinstance(self.directions, int) or not 4 <= self.directions <= MAX_DIRECTIONS:
            raise RunError(f"--directions: expected an integer in [4, {MAX_DIRECTIONS}], got "
                           f"{self.directions!r}")
        if not 0 <= self.refine_tolerance_mm <= MAX_REFINE_TOLERANCE_MM:
            raise RunError(f"--refine-tolerance-mm: expected a number in [0, "
                           f"{MAX_REFINE_TOLERANCE_MM:g}] mm, got {self.refine_tolerance_mm!r}")
        if not isinstance(self.midline_directions, int) or not (
                0 <= self.midline_directions <= MAX_DIRECTIONS - self.directions):
            raise RunError(f"--midline-directions: expected an integer in [0, "
                           f"{MAX_DIRECTIONS - self.directions}], got "
                           f"{self.midline_directions!r}")
        if self.refine_budget is not None and (
                not isinstance(self.refine_budget, int)
                or not 0 <= self.refine_budget <= MAX_DIRECTIONS - self.directions):
            raise RunError(f"--refine-budget: expected an integer in [0, "
                           f"{MAX_DIRECTIONS - self.directions}] (directions in all at most "
                           f"{MAX_DIRECTIONS}), got {self.refine_budget!r}")
        if not 0 < self.goal_distance_mm <= MAX_GOAL_DISTANCE_MM:
            raise RunError(f"goal distance: expected a number > 0 and <= "
                           f"{MAX_GOAL_DISTANCE_MM:g} mm, got {self.goal_distance_mm!r}")
        if not 0 < self.duration_s <= MAX_DURATION_S:
            raise RunError(f"--duration: expected a number > 0 and <= {MAX_DURATION_S:g} s, got "
                           f"{self.duration_s!r}")


def run_key(config: JawConfig, settings: RunSettings) -> str:
    """sha256 of the config and the settings together."""
    return config_hash({"config": config.raw, "settings": asdict(settings)})
