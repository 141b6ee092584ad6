"""A corridor that splits into two (paper Fig. 1c)."""

from dataclasses import dataclass

import numpy as np

from corridorsb3 import Corridor, Goal, Layout, Route, Scenario


@dataclass
class Split(Scenario):
    """A southbound trunk corridor, then an eastbound or a westbound branch, each with its own goal.

    On leaving the trunk, each aircraft is assigned a branch at random (from the env's seeded generator).

    :param trunk_length_m: corridor 1 (paper: 2.0 km).
    :param branch_length_m: corridors 2 and 3 (paper: 1.2 km).
    :param turn_radius_m: radius of the quarter turn from the trunk into a branch.
    :param goal_after_exit_m: distance from a branch's exit to its goal.
    :param east_probability: chance of being assigned the eastbound branch.
    """

    description = "a 2.0 km southbound corridor that splits into 1.2 km east- and westbound branches"
    recipes = {"paper": "recipes/split.yaml", "authors-code": "recipes/split.authors-code.yaml"}

    trunk_length_m: float = 2000.0
    branch_length_m: float = 1200.0
    width_m: float = 600.0
    turn_radius_m: float = 700.0
    goal_after_exit_m: float = 800.0
    east_probability: float = 0.5

    def make_layout(self) -> Layout:
        top = 0.5 * self.trunk_length_m
        y = -top - self.turn_radius_m
        r, lb, far = self.turn_radius_m, self.branch_length_m, self.turn_radius_m + self.branch_length_m
        trunk = Corridor(0.0, top, -np.pi / 2, self.trunk_length_m, self.width_m)
        east = Corridor(r, y, 0.0, lb, self.width_m)
        west = Corridor(-r, y, np.pi, lb, self.width_m)
        goals = (Goal(far + self.goal_after_exit_m, y), Goal(-far - self.goal_after_exit_m, y))
        return Layout((trunk, east, west), goals)

    def routes(self, rng: np.random.Generator, n_agents: int) -> list[Route]:
        return [Route((0,), None) for _ in range(n_agents)]

    def on_exit(self, rng: np.random.Generator, agent: int, route: Route, corridor: int) -> Route:
        if corridor != 0:
            return route
        branch = 1 if rng.random() < self.east_probability else 2
        return Route((0, branch), branch - 1)
