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

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(4)
_GL_NODES = 0.5 * (_GL_NODES + 1.0)  # on [0, 1]
_GL_WEIGHTS = 0.5 * _GL_WEIGHTS


def scale_action(action: np.ndarray, aircraft: AircraftConfig) -> tuple[np.ndarray, np.ndarray]:
    """Map normalised actions ``(N, 2)`` in ``[-1, 1]`` (clipped) to turn rate (rad/s) and acceleration (m/s^2).

    The map is linear on each axis: -1 -> ``-omega_max`` / ``a_min``, +1 -> ``omega_max`` / ``a_max``.
    """
    u = np.clip(action, -1.0, 1.0)
    omega = u[:, 0] * aircraft.omega_max_radps
    a_lo, a_hi = aircraft.a_min_mps2, aircraft.a_max_mps2
    accel = a_lo + 0.5 * (u[:, 1] + 1.0) * (a_hi - a_lo)
    return omega, accel


def _segment(x0: np.ndarray, theta0: np.ndarray, v0: np.ndarray, omega: np.ndarray, accel: np.ndarray,
             t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """Displacement ``(N, 2)`` over ``[t0, t1]`` for ``theta = theta0 + omega t`` and ``v = v0 + accel t``."""
    h = (t1 - t0)[:, None]
    t = t0[:, None] + h * _GL_NODES[None, :]
    theta = theta0[:, None] + omega[:, None] * t
    v = v0[:, None] + accel[:, None] * t
    w = h * _GL_WEIGHTS[None, :] * v
    return x0 + np.stack([(w * np.cos(theta)).sum(axis=1), (w * np.sin(theta)).sum(axis=1)], axis=-1)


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
    t_sat = np.clip(np.nan_to_num(t_sat, nan=0.0, posinf=dt_s), 0.0, dt_s)
    zero = np.zeros_like(speed)
    mid = _segment(pos, heading, speed, omega, accel, zero, t_sat)
    v_sat = np.clip(speed + accel * t_sat, v_lo, v_hi)
    # After saturation the speed is constant; the heading keeps turning from where it was at t_sat.
    new_pos = _segment(mid, heading + omega * t_sat, v_sat, omega, zero, zero, np.full_like(speed, dt_s) - t_sat)
    new_heading = heading + omega * dt_s
    new_speed = np.clip(speed + accel * dt_s, v_lo, v_hi)
    return new_pos, new_heading, new_speed
