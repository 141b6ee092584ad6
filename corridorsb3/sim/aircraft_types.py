"""Per-aircraft kinematic limits, for fleets that mix aircraft types (``EnvConfig.aircraft_mix``, a network
inflow's ``aircraft:``): the :class:`~corridorsb3.sim.config.AircraftConfig` fields as ``(N,)`` arrays, which the
dynamics, the spawn and the observation read in place of one type's scalars."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .config import AircraftConfig

#: The limits an :class:`AircraftLimits` holds, one ``(N,)`` array each (AircraftConfig's field names).
LIMIT_FIELDS = tuple(f.name for f in fields(AircraftConfig))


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
