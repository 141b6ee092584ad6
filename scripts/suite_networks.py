"""Write the designed networks of the held-out suite (#32) to scenarios/networks/held-out/, and two draws of the
generator that no training drew from (seeds from a range of their own), to scenarios/networks/held-out/drawn/.

    python scripts/suite_networks.py [--check]

Each designed network is laid out with the generator's own arc rule (corridorsb3.sim.generator.turn_end: the next
entrance is where a turn on the given radius ends), 600 m wide corridors, turns on 700-850 m radii (1.7-2.1 times the
paper preset's tightest, 411 m), and passes the generator's checks (no overlaps, 10 aircraft at separation, nothing
the observation would clip). No shipped model trained on any of them. --check compares the files with what this
script would write, and fails if they differ.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "scenarios" / "networks" / "held-out"
#: Seeds of the drawn members: training draws seeds from its episodes' generators (0 .. 2^31 - 2), so any fixed
#: seed is as unseen as another; these are the suite's by convention.
DRAWN_SEEDS = (900001, 900002)
WIDTH_M = 600.0
SPAWN = {"gap_m": 400.0, "depth_m": 1800.0, "width_m": 1500.0}


def _unit(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])


class Builder:
    """Corridors laid end to end by turns, goals after exits, inflows: a network file's content."""

    def __init__(self, name: str, comment: str) -> None:
        self.name, self.comment = name, comment
        self.corridors: list[dict] = []
        self.goals: list[dict] = []
        self.inflows: list[dict] = []

    def corridor(self, cid: str, entrance: np.ndarray, heading_deg: float, length_m: float) -> dict:
        c = {"id": cid, "entrance_m": [round(float(entrance[0]), 1), round(float(entrance[1]), 1)],
             "heading_deg": heading_deg, "length_m": length_m, "width_m": WIDTH_M}
        self.corridors.append(c)
        return c

    @staticmethod
    def exit_of(c: dict) -> np.ndarray:
        return np.array(c["entrance_m"]) + c["length_m"] * _unit(c["heading_deg"])

    def after(self, c: dict, cid: str, turn_deg: float, radius_m: float, length_m: float, gap_m: float = 400.0
              ) -> dict:
        """A corridor after ``c``: a turn of ``turn_deg`` (positive: left) on ``radius_m``, or straight on after
        ``gap_m`` for a turn of 0."""
        from corridorsb3.sim.generator import turn_end

        h = c["heading_deg"]
        at = (self.exit_of(c) + gap_m * _unit(h) if turn_deg == 0 else
              turn_end(self.exit_of(c), math.radians(h), math.radians(turn_deg), radius_m))
        return self.corridor(cid, at, h + turn_deg, length_m)

    def feeder(self, into: dict, cid: str, turn_deg: float, radius_m: float, length_m: float, gap_m: float = 400.0
               ) -> dict:
        """A corridor whose exit leads into ``into``'s entrance by a turn of ``turn_deg`` (the arc run backwards)."""
        from corridorsb3.sim.generator import turn_end

        h = into["heading_deg"] - turn_deg
        start = np.array(into["entrance_m"])
        exit_ = (start - gap_m * _unit(h) if turn_deg == 0 else
                 start - turn_end(np.zeros(2), math.radians(h), math.radians(turn_deg), radius_m))
        c = self.corridor(cid, exit_ - length_m * _unit(h), h, length_m)
        c["next"] = into["id"]
        return c

    def split(self, trunk: dict, turns: tuple[float, ...], radius_m: float, length_m: float, goal_gap_m: float,
              shares: tuple[float, ...]) -> None:
        """Branches ``B1, B2, ...`` after ``trunk``, one per turn, each to its own goal, taken with ``shares``."""
        ids = []
        for k, turn in enumerate(turns):
            br = self.after(trunk, f"B{k + 1}", turn, radius_m, length_m)
            self.goal(br, goal_gap_m)
            ids.append(br["id"])
        trunk["next"] = dict(zip(ids, shares))

    def goal(self, c: dict, gap_m: float) -> None:
        gid = f"G{len(self.goals) + 1}"
        p = self.exit_of(c) + gap_m * _unit(c["heading_deg"])
        self.goals.append({"id": gid, "position_m": [round(float(p[0]), 1), round(float(p[1]), 1)]})
        c["goal"] = gid

    def inflow(self, c: dict, share: float) -> None:
        self.inflows.append({"id": f"in{len(self.inflows) + 1}", "corridor": c["id"], "share": share,
                             "spawn": dict(SPAWN)})

    def text(self) -> str:
        head = "".join(f"# {line}\n" for line in self.comment.splitlines())
        doc = {"format": 1, "name": self.name, "corridors": self.corridors, "goals": self.goals,
               "inflows": self.inflows, "episode": {"episode_s": 400.0}}
        return head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120)


def designed() -> list[Builder]:
    out = []
    b = Builder("left-turn", "Held-out suite (#32), designed: a 2.0 km southbound corridor, a 60° left turn on an 800 m\n"
                             "radius, a 1.6 km corridor and a goal 900 m past its exit.")
    c1 = b.corridor("C1", np.array([0.0, 1000.0]), -90.0, 2000.0)
    c2 = b.after(c1, "C2", 60.0, 800.0, 1600.0)
    c1["next"] = "C2"
    b.goal(c2, 900.0)
    b.inflow(c1, 1.0)
    out.append(b)

    b = Builder("right-turn", "Held-out suite (#32), designed: a 1.8 km southbound corridor, a 75° right turn on a 750 m\n"
                              "radius, a 1.4 km corridor and a goal 800 m past its exit.")
    c1 = b.corridor("C1", np.array([0.0, 900.0]), -90.0, 1800.0)
    c2 = b.after(c1, "C2", -75.0, 750.0, 1400.0)
    c1["next"] = "C2"
    b.goal(c2, 800.0)
    b.inflow(c1, 1.0)
    out.append(b)

    b = Builder("merge-3", "Held-out suite (#32), designed: three 1.5 km feeders, one from each side on 75° turns\n"
                           "(750 m radius) and one straight on (400 m gap), merge into a 1.8 km eastbound trunk; one\n"
                           "goal 900 m past it. Three inflows of equal share.")
    t = b.corridor("T1", np.array([0.0, 0.0]), 0.0, 1800.0)
    b.goal(t, 900.0)
    for k, turn in enumerate((75.0, 0.0, -75.0)):
        b.inflow(b.feeder(t, f"F{k + 1}", turn, 750.0, 1500.0), [0.333333, 0.333333, 0.333334][k])
    out.append(b)

    b = Builder("split-3", "Held-out suite (#32), designed: a 2.0 km southbound trunk that splits three ways: 70° left and\n"
                           "right on 750 m radii, and straight on after 400 m; 1.2 km branches, each to its own goal\n"
                           "800 m past its exit, a third of the traffic each.")
    t = b.corridor("T1", np.array([0.0, 1000.0]), -90.0, 2000.0)
    b.split(t, (70.0, 0.0, -70.0), 750.0, 1200.0, 800.0, (0.333333, 0.333333, 0.333334))
    b.inflow(t, 1.0)
    out.append(b)

    b = Builder("chain-3", "Held-out suite (#32), designed: a chain of three corridors with turns both ways: 1.6 km\n"
                           "southbound, 50° left on 700 m, 1.4 km, 80° right on 850 m, 1.4 km, then a goal 900 m past.")
    c1 = b.corridor("C1", np.array([0.0, 800.0]), -90.0, 1600.0)
    c2 = b.after(c1, "C2", 50.0, 700.0, 1400.0)
    c3 = b.after(c2, "C3", -80.0, 850.0, 1400.0)
    c1["next"], c2["next"] = "C2", "C3"
    b.goal(c3, 900.0)
    b.inflow(c1, 1.0)
    out.append(b)

    b = Builder("two-inflows-split", "Held-out suite (#32), designed: two inflows whose 1.6 km feeders merge on 60° turns\n"
                                     "(750 m radius) into a 1.6 km northbound trunk, which splits into two 1.2 km branches\n"
                                     "on 60° turns (750 m), each to its own goal 800 m past its exit.")
    t = b.corridor("T1", np.array([0.0, 0.0]), 90.0, 1600.0)
    b.split(t, (60.0, -60.0), 750.0, 1200.0, 800.0, (0.5, 0.5))
    for k, turn in enumerate((60.0, -60.0)):
        b.inflow(b.feeder(t, f"F{k + 1}", turn, 750.0, 1600.0), 0.5)
    out.append(b)
    return out


def drawn() -> dict[str, str]:
    from corridorsb3.sim.generator import RandomNetworks, sample_network

    space = RandomNetworks()
    space.validate()
    return {f"random-{s}": sample_network(space, s, with_text=True).text for s in DRAWN_SEEDS}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    from corridorsb3.envs.env import resolve
    from corridorsb3.sim.generator import RandomNetworks, _check_clear
    from corridorsb3.sim.network import parse_network
    from corridorsb3.sim.network_scenario import network_scenario_class

    files = {OUT / f"{b.name}.yaml": b.text() for b in designed()}
    files.update({OUT / "drawn" / f"{name}.yaml": text for name, text in drawn().items()})
    bad = 0
    for path, text in files.items():
        net = parse_network(text, str(path))
        _check_clear(net)
        scn, config = resolve(network_scenario_class(net, str(path))())
        scn.check_fleet(10, config)
        if args.check:
            if not path.is_file() or path.read_text() != text:
                print(f"{path.relative_to(ROOT)}: differs from what this script writes", file=sys.stderr)
                bad += 1
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".yaml.tmp")
        tmp.write_text(text)
        tmp.replace(path)
        print(f"wrote {path.relative_to(ROOT)}: {net.counts()}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
