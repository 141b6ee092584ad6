"""Single corridor with a post-exit metering point (paper Fig. 1a)."""

from dataclasses import dataclass

import numpy as np

from corridorsb3 import Corridor, Goal, Layout, Scenario


@dataclass
class Single(Scenario):
    """One vertical corridor flown southwards; the goal is a metering point past its exit.

    :param length_m: corridor length (paper: 1.6 km).
    :param width_m: corridor width.
    :param goal_after_exit_m: distance from the exit to the metering point, along the axis.
    """

    description = "one 1.6 km corridor, then a metering point 1 km past the exit"
    recipes = {"paper": "recipes/single.yaml", "authors-code": "recipes/single.authors-code.yaml"}

    length_m: float = 1600.0
    width_m: float = 600.0
    goal_after_exit_m: float = 1000.0

    @classmethod
    def default_hyperparams(cls) -> dict:
        return {"total_timesteps": 1_500_000}  # one corridor is learnt in a third of the others' budget

    def make_layout(self) -> Layout:
        top = 0.5 * self.length_m
        corridor = Corridor(0.0, top, -np.pi / 2, self.length_m, self.width_m)
        return Layout((corridor,), (Goal(0.0, -top - self.goal_after_exit_m),))
