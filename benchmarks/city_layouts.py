"""Writes the held-out city suite (scenarios/networks/held-out/city/, #49): four networks of 12-20 corridors laid out
from turns of 900 m radius (corridorsb3.sim.generator.turn_end), one of them under a stream. No model trained on
them and no controller was tuned on them; the layouts were fixed before anything flew them.

    python benchmarks/city_layouts.py [--out scenarios/networks/held-out/city]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from corridorsb3.fileio import atomic_path
from corridorsb3.sim.generator import turn_end

RADIUS_M = 900.0
GAP_M = 600.0   # a straight joint


def _u(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])


class Layout:
    """Corridors placed one after another: ``after`` a corridor's exit, or ``before`` a corridor's entrance."""

    def __init__(self) -> None:
        self.corridors: dict[str, dict] = {}

    def put(self, cid: str, entrance: np.ndarray, heading_deg: float, length_m: float, nxt: dict) -> None:
        self.corridors[cid] = {"id": cid, "entrance_m": [round(float(entrance[0]), 1), round(float(entrance[1]), 1)],
                               "heading_deg": heading_deg, "length_m": length_m, "width_m": 600, **nxt}

    def exit(self, cid: str) -> tuple[np.ndarray, float]:
        c = self.corridors[cid]
        return np.array(c["entrance_m"]) + c["length_m"] * _u(c["heading_deg"]), c["heading_deg"]

    def after(self, prev: str, cid: str, turn_deg: float, length_m: float, nxt: dict) -> None:
        """``cid`` follows ``prev``'s exit through a turn of ``turn_deg`` (0: straight on, ``GAP_M`` later)."""
        p, h = self.exit(prev)
        if turn_deg == 0:
            self.put(cid, p + GAP_M * _u(h), h, length_m, nxt)
        else:
            self.put(cid, turn_end(p, math.radians(h), math.radians(turn_deg), RADIUS_M), h + turn_deg, length_m, nxt)

    def before(self, nxt_id: str, cid: str, turn_deg: float, length_m: float) -> None:
        """``cid`` leads into ``nxt_id``'s entrance through a turn of ``turn_deg``."""
        c = self.corridors[nxt_id]
        e, h = np.array(c["entrance_m"]), c["heading_deg"]
        h0 = h - turn_deg
        x = e - GAP_M * _u(h) if turn_deg == 0 else turn_end(e, math.radians(h) + math.pi, -math.radians(turn_deg),
                                                              RADIUS_M)
        self.put(cid, x - length_m * _u(h0), h0, length_m, {"next": nxt_id})

    def goal_after(self, cid: str, gap_m: float = 900.0) -> list[float]:
        p, h = self.exit(cid)
        return [round(float(v), 1) for v in p + gap_m * _u(h)]


def _text(name: str, header: str, lay: Layout, goals: dict, inflows: list[dict], episode: dict) -> str:
    def flow(d: dict) -> str:
        items = []
        for k, v in d.items():
            if isinstance(v, dict):
                v = "{" + ", ".join(f"{a}: {b}" for a, b in v.items()) + "}"
            elif isinstance(v, list):
                v = "[" + ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v) + "]"
            items.append(f"{k}: {v}")
        return "{" + ", ".join(items) + "}"

    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += ["format: 1", f"name: {name}", "corridors:"]
    lines += [f"  - {flow(c)}" for c in lay.corridors.values()]
    lines += ["goals:"] + [f"  - {flow({'id': g, 'position_m': p, 'metering_interval_s': 6})}" for g, p in goals.items()]
    lines += ["inflows:"] + [f"  - {flow(f)}" for f in inflows]
    lines += ["episode:"] + [f"  {k}: {v}" for k, v in episode.items()]
    return "\n".join(lines) + "\n"


def city_12() -> str:
    lay = Layout()
    lay.put("T1", np.zeros(2), 0, 1500, {"next": "T2"})
    lay.after("T1", "T2", 0, 1500, {"next": "T3"})
    lay.after("T2", "T3", 0, 1500, {"next": "T4"})
    lay.after("T3", "T4", 0, 1200, {"next": {"A1": 0.6, "B1": 0.4}})
    lay.after("T4", "A1", 45, 1400, {"next": "A2"})
    lay.after("A1", "A2", -45, 1400, {"goal": "G_east"})
    lay.after("T4", "B1", -90, 1400, {"next": "B2"})
    lay.after("B1", "B2", 0, 1400, {"goal": "G_south"})
    lay.before("T1", "W2", 0, 1500)
    lay.before("W2", "W1", 0, 1500)
    lay.before("T1", "S2", -45, 1500)
    lay.before("S2", "S1", 0, 1500)
    goals = {"G_east": lay.goal_after("A2"), "G_south": lay.goal_after("B2")}
    inflows = [{"id": "west", "corridor": "W1", "share": 0.5}, {"id": "south", "corridor": "S1", "share": 0.5}]
    return _text("city-12", "Held-out city suite (#49): 12 corridors, two feeders merging into a trunk of four, a split into\n"
                 "two branches of two, two metered goals. Written by benchmarks/city_layouts.py.",
                 lay, goals, inflows, {"aircraft": 40, "episode_s": 600})


def city_14() -> str:
    lay = Layout()
    lay.put("T1", np.zeros(2), 0, 1400, {"next": "T2"})
    lay.after("T1", "T2", 0, 1400, {"next": "T3"})
    lay.after("T2", "T3", 0, 1400, {"next": "T4"})
    lay.after("T3", "T4", 0, 1400, {"next": {"E1": 0.5, "D1": 0.5}})
    lay.after("T4", "E1", 0, 1400, {"goal": "G_east"})
    lay.after("T4", "D1", -90, 1300, {"next": "D2"})
    lay.after("D1", "D2", 0, 1300, {"next": "D3"})
    lay.after("D2", "D3", 0, 1000, {"goal": "G_south"})
    lay.before("T1", "W2", 0, 1400)
    lay.before("W2", "W1", 0, 1400)
    lay.before("T1", "S2", -45, 1400)
    lay.before("S2", "S1", 0, 1400)
    lay.before("T3", "N2", 45, 1400)   # the north feeder merges into T3 from the north-west
    lay.before("N2", "N1", 0, 1400)
    goals = {"G_east": lay.goal_after("E1"), "G_south": lay.goal_after("D3")}
    inflows = [{"id": "west", "corridor": "W1", "share": 0.4}, {"id": "south", "corridor": "S1", "share": 0.3},
               {"id": "north", "corridor": "N1", "share": 0.3}]
    return _text("city-14", "Held-out city suite (#49): 14 corridors, three feeders, two merges (T1, T3), a split at T4,\n"
                 "two metered goals. Written by benchmarks/city_layouts.py.",
                 lay, goals, inflows, {"aircraft": 40, "episode_s": 600})


def _city_18_like(lay: Layout, extra_north: bool, extra_south: bool) -> dict:
    """17 corridors (T1-T6, two branches of two and three, three feeders of two), and one more on either branch."""
    lay.put("T1", np.zeros(2), 0, 1500, {"next": "T2"})
    lay.after("T1", "T2", 0, 1500, {"next": {"T3": 0.5, "U1": 0.5}})
    lay.after("T2", "T3", 0, 1500, {"next": "T4"})
    lay.after("T2", "U1", -90, 1400, {"next": "U2"})
    lay.after("U1", "U2", 0, 1400, {"next": "U3"} if extra_south else {"goal": "G_south"})
    if extra_south:
        lay.after("U2", "U3", 0, 1200, {"goal": "G_south"})
    lay.after("T3", "T4", 0, 1500, {"next": {"T5": 0.5, "D1": 0.5}})
    lay.before("T4", "N2", 45, 1500)
    lay.before("N2", "N1", 0, 1500)
    lay.after("T4", "T5", 0, 1200, {"next": "T6"})
    lay.after("T5", "T6", 0, 1200, {"goal": "G_east"})
    lay.after("T4", "D1", 90, 1400, {"next": "D2"})
    lay.after("D1", "D2", 0, 1400, {"next": "D3"})
    lay.after("D2", "D3", 0, 1200, {"next": "D4"} if extra_north else {"goal": "G_north"})
    if extra_north:
        lay.after("D3", "D4", 0, 1000, {"goal": "G_north"})
    lay.before("T1", "W2", 0, 1500)
    lay.before("W2", "W1", 0, 1500)
    lay.before("T1", "S2", -45, 1500)
    lay.before("S2", "S1", 0, 1500)
    return {"G_east": lay.goal_after("T6"), "G_north": lay.goal_after("D4" if extra_north else "D3"),
            "G_south": lay.goal_after("U3" if extra_south else "U2")}


def city_16() -> str:
    lay = Layout()
    goals = _city_18_like(lay, extra_north=False, extra_south=False)
    lay.corridors.pop("T6")
    lay.corridors["T5"]["goal"] = "G_east"
    lay.corridors["T5"].pop("next")
    goals["G_east"] = lay.goal_after("T5")
    inflows = [{"id": "west", "corridor": "W1", "share": 0.4}, {"id": "south", "corridor": "S1", "share": 0.3},
               {"id": "north", "corridor": "N1", "share": 0.3}]
    return _text("city-16", "Held-out city suite (#49): 16 corridors, three feeders, two merges (T1, T4), two splits (T2,\n"
                 "T4), three metered goals. Written by benchmarks/city_layouts.py.",
                 lay, goals, inflows, {"aircraft": 40, "episode_s": 600})


def city_20_stream() -> str:
    lay = Layout()
    goals = _city_18_like(lay, extra_north=True, extra_south=True)
    lay.before("N1", "N0", 0, 1000)
    inflows = [{"id": "west", "corridor": "W1", "rate_per_hour": 60}, {"id": "south", "corridor": "S1", "rate_per_hour": 60},
               {"id": "north", "corridor": "N0", "rate_per_hour": 60}]
    return _text("city-20-stream", "Held-out city suite (#49): 20 corridors under a stream of 180 aircraft an hour (three\n"
                 "inflows of 60/h), two merges, two splits, three metered goals. Written by benchmarks/city_layouts.py.",
                 lay, goals, inflows, {"aircraft": 60, "episode_s": 3600, "max_flight_s": 1800})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "scenarios/networks/held-out/city"))
    out = Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)
    for name, make in (("city-12", city_12), ("city-14", city_14), ("city-16", city_16),
                       ("city-20-stream", city_20_stream)):
        with atomic_path(out / f"{name}.yaml", suffix=".yaml") as tmp:
            Path(tmp).write_text(make())
        print(f"wrote {out / name}.yaml")


if __name__ == "__main__":
    main()
