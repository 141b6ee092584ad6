"""Per-aircraft kinematic limits, for fleets that mix aircraft types (``EnvConfig.aircraft_mix``, a network
inflow's ``aircraft:``): the :class:`~corridorsb3.sim.config.AircraftConfig` fields as ``(N,)`` arrays, which the
dynamics, the spawn and the observation read in place of one type's scalars."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Mapping, Sequence

import numpy as np

from .config import AIRCRAFT_PRESETS, AircraftConfig, EnvConfig

#: The limits an :class:`AircraftLimits` holds, one ``(N,)`` array each (AircraftConfig's field names).
LIMIT_FIELDS = tuple(f.name for f in fields(AircraftConfig))


def tightest_turn_m(config: EnvConfig) -> float:
    """The largest of the tightest turn radii, ``v_min / omega_max``, m, over every type ``config`` flies (its
    ``aircraft`` and its mix): the turn every aircraft of the fleet can fly."""
    return max(t.v_min_mps / t.omega_max_radps for t in TypeTable.of(config).flown)


@dataclass(frozen=True)
class TypeTable:
    """The aircraft types of a fleet and the probabilities each inflow's aircraft draw them with.

    :param types: ``config.aircraft`` first, then every other preset that a mix names, in name order.
    :param p: ``(F + 1, T)``: row ``f`` an inflow's probabilities, the last row the env's (for an aircraft of no
        inflow with a mix of its own).
    """

    types: tuple[AircraftConfig, ...]
    p: np.ndarray

    @classmethod
    def of(cls, config: EnvConfig, inflow_mixes: Sequence[Mapping[str, float] | None] = ()) -> "TypeTable":
        """:param inflow_mixes: per inflow, its mix (preset names with weights) or ``None``: the env's
        (``config.aircraft_mix``; empty: every aircraft is ``config.aircraft``)."""
        names = sorted(set(config.aircraft_mix).union(*(set(m or ()) for m in inflow_mixes)))
        types = [config.aircraft] + [t for t in dict.fromkeys(AIRCRAFT_PRESETS[k] for k in names)
                                     if t != config.aircraft]

        def row(mix: Mapping[str, float] | None) -> np.ndarray:
            out = np.zeros(len(types))
            if not mix:
                out[0] = 1.0
                return out
            for k, w in mix.items():
                out[types.index(AIRCRAFT_PRESETS[k])] += float(w)
            return out / out.sum()

        env = row(config.aircraft_mix)
        rows = [env if not m else row(m) for m in inflow_mixes] + [env]
        return cls(tuple(types), np.array(rows).reshape(len(rows), len(types)))

    @property
    def flown(self) -> tuple[AircraftConfig, ...]:
        """The types some aircraft may draw (a positive probability in some row)."""
        return tuple(t for t, p in zip(self.types, self.p.max(axis=0)) if p > 0)

    @property
    def one_type(self) -> bool:
        """Whether every aircraft is ``config.aircraft`` (what a layer or a bridge of one type's limits needs)."""
        return not (self.p[:, 1:] > 0).any()

    def draw(self, rng: np.random.Generator, inflows: np.ndarray) -> np.ndarray:
        """``(K,)`` types of ``K`` aircraft of ``inflows`` (``-1``: none, the env's mix). Draws from ``rng`` only
        where some aircraft has a choice, so that a fleet of one type draws what it drew before types existed."""
        inflows = np.asarray(inflows, dtype=int)
        # An inflow the table has no row for (an episode's own network under a per-episode scenario): the env's.
        p = self.p[np.where((inflows >= 0) & (inflows < len(self.p) - 1), inflows, -1)]
        single = (p > 0).sum(axis=1) == 1
        if single.all():
            return np.argmax(p, axis=1)
        u = rng.random(len(p))
        cum = np.cumsum(p, axis=1)
        return np.minimum((cum[:, :-1] <= u[:, None]).sum(axis=1), len(self.types) - 1)


@dataclass(frozen=True)
class AircraftLimits:
    """The limits of ``N`` aircraft, one entry each: m/s, m/s^2 and rad/s, as in :class:`AircraftConfig`.

    :param v_min_mps: ``(N,)``; likewise every field.
    """

    v_min_mps: np.ndarray
    v_max_mps: np.ndarray
    a_min_mps2: np.ndarray
    a_max_mps2: np.ndarray
    omega_max_radps: np.ndarray

    @classmethod
    def uniform(cls, aircraft: AircraftConfig, n: int) -> "AircraftLimits":
        """``n`` aircraft of one type."""
        return cls(**{name: np.full(n, float(getattr(aircraft, name))) for name in LIMIT_FIELDS})

    @classmethod
    def of_types(cls, types: tuple[AircraftConfig, ...], index: np.ndarray) -> "AircraftLimits":
        """The limits of aircraft whose types are ``types[index]``; ``index`` ``(N,)`` int."""
        index = np.asarray(index, dtype=int)
        table = np.array([[float(getattr(t, name)) for name in LIMIT_FIELDS] for t in types])   # (T, 5)
        return cls(*(table[index, k] for k in range(len(LIMIT_FIELDS))))

    def rows(self, index: np.ndarray | slice) -> "AircraftLimits":
        """The limits of a subset of the aircraft."""
        return AircraftLimits(*(getattr(self, name)[index] for name in LIMIT_FIELDS))

    def set_rows(self, rows: np.ndarray | slice, types: tuple[AircraftConfig, ...], index: np.ndarray) -> None:
        """Give aircraft ``rows`` the limits of ``types[index]`` in place (a spawn; the arrays are the fleet's)."""
        new = AircraftLimits.of_types(types, index)
        for name in LIMIT_FIELDS:
            getattr(self, name)[rows] = getattr(new, name)
