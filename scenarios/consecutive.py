"""Two consecutive corridors (paper Fig. 1b)."""

from dataclasses import dataclass

import numpy as np

from corridorsb3 import Corridor, Goal, Layout, Scenario


@dataclass
class Consecutive(Scenario):
    """A vertical corridor flown southwards, then a horizontal one flown eastwards.

    Corridor 2's entrance lies a quarter circle of ``turn_radius_m`` from corridor 1's exit, flyable at
    ``turn_radius_m * omega_max`` (52.5 m/s for the defaults), above the minimum speed.

    :param length1_m: first corridor (paper: 2.0 km).
    :param length2_m: second corridor (paper: 1.2 km).
    :param turn_radius_m: radius of the quarter turn between them (the tightest at v_min is 412 m).
    :param goal_after_exit_m: distance from corridor 2's exit to the goal.
    """

    description = "a 2.0 km southbound corridor, a quarter turn, then a 1.2 km eastbound corridor"
    recipes = {"paper": "recipes/consecutive.yaml", "authors-code": "recipes/consecutive.authors-code.yaml"}

    length1_m: float = 2000.0
    length2_m: float = 1200.0
    width_m: float = 600.0
    turn_radius_m: float = 700.0
    goal_after_exit_m: float = 800.0

    def make_layout(self) -> Layout:
        top = 0.5 * self.length1_m
        first = Corridor(0.0, top, -np.pi / 2, self.length1_m, self.width_m)
        y2 = -top - self.turn_radius_m
        second = Corridor(self.turn_radius_m, y2, 0.0, self.length2_m, self.width_m)
        goal = Goal(self.turn_radius_m + self.length2_m + self.goal_after_exit_m, y2)
        return Layout((first, second), (goal,))
