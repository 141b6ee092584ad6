"""Kinematics of eq. (1): x' = v cos(theta), y' = v sin(theta), theta' = omega, v' = a.

The action is held for one step. Heading is then linear in time and speed is linear until it saturates at
``v_min`` or ``v_max``, after which it is constant. Position is the integral of ``v(t) [cos, sin](theta(t))``,
computed on the two pieces (before and after saturation) by 4-point Gauss-Legendre quadrature. The integrand
is smooth on each piece and the heading turns at most 0.075 rad per second, so the quadrature error is far
below a millimetre per step (measured against ``solve_ivp`` in the tests).
"""

from __future__ import annotations

import numpy as np

from .config import AircraftConfig
from .geometry import clamp

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(4)
_GL_NODES = 0.5 * (_GL_NODES + 1.0)  # on [0, 1]
_GL_WEIGHTS = 0.5 * _GL_WEIGHTS


def scale_action(action: np.ndarray, aircraft: AircraftConfig) -> tuple[np.ndarray, np.ndarray]:
    """Map normalised actions ``(N, 2)`` in ``[-1, 1]`` (clipped) to turn rate (rad/s) and acceleration (m/s^2).

    The map is linear on each axis: -1 -> ``-omega_max`` / ``a_min``, +1 -> ``omega_max`` / ``a_max``.
    """
    u = clamp(np.asarray(action), -1.0, 1.0)
    omega = u[:, 0] * aircraft.omega_max_radps
    a_lo, a_hi = aircraft.a_min_mps2, aircraft.a_max_mps2
    accel = a_lo + 0.5 * (u[:, 1] + 1.0) * (a_hi - a_lo)
    return omega, accel


def integrate(pos: np.ndarray, heading: np.ndarray, speed: np.ndarray, omega: np.ndarray, accel: np.ndarray,
              dt_s: float, aircraft: AircraftConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Advance ``N`` aircraft by ``dt_s`` under constant turn rate and acceleration.

    :param pos: ``(N, 2)`` positions in m.
    :param heading: ``(N,)`` headings in rad.
    :param speed: ``(N,)`` speeds in m/s, within the aircraft's limits.
    :param omega: ``(N,)`` turn rates in rad/s.
    :param accel: ``(N,)`` accelerations in m/s^2.
    :return: new ``(pos, heading, speed)``; speed saturates at its limits, it never reverses.
    """
    v_lo, v_hi = aircraft.v_min_mps, aircraft.v_max_mps
    target = np.where(accel >= 0.0, v_hi, v_lo)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_sat = np.where(accel != 0.0, (target - speed) / accel, np.inf)
    # Speeds lie within the limits, so t_sat >= 0 and only accel == 0 gives inf (never saturates: dt).
    t_sat = np.minimum(np.maximum(t_sat, 0.0), dt_s)[:, None]
    # Both pieces in one quadrature: 4 nodes on [0, t_sat], 4 on [t_sat, dt]; v = v0 + a * min(t, t_sat).
    t = np.concatenate([t_sat * _GL_NODES, t_sat + (dt_s - t_sat) * _GL_NODES], axis=1)        # (N, 8)
    w = np.concatenate([t_sat * _GL_WEIGHTS, (dt_s - t_sat) * _GL_WEIGHTS], axis=1)
    theta = heading[:, None] + omega[:, None] * t
    v = speed[:, None] + accel[:, None] * np.minimum(t, t_sat)
    wv = w * v
    new_pos = pos + np.stack([(wv * np.cos(theta)).sum(axis=1), (wv * np.sin(theta)).sum(axis=1)], axis=-1)
    new_heading = heading + omega * dt_s
    new_speed = clamp(speed + accel * dt_s, v_lo, v_hi)
    return new_pos, new_heading, new_speed
