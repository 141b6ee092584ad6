"""The metering rule: a goal accepts an arrival only when its interval has passed since the last one it accepted.
Pure functions of the engine's arrays, per goal of each episode (``key = episode * G + goal``)."""

from __future__ import annotations

import numpy as np

from .geometry import clamp


def accept_arrivals(ready: np.ndarray, key: np.ndarray, dist: np.ndarray, now_s: np.ndarray,
                    last_arrival_s: np.ndarray, interval_s: np.ndarray) -> np.ndarray:
    """Of the aircraft ``ready`` to arrive (phase 3, within the goal radius), each goal accepts the nearest one, and
    only if its interval has passed since its last accepted arrival; a goal without metering (interval 0) accepts
    every one of them, as the authors' ``done()`` does.

    :param ready: ``(M,)``; ``key`` ``(M,)`` each aircraft's goal as ``episode * G + goal``; ``dist`` ``(M,)`` its
        distance to it, m.
    :param now_s: ``(B,)`` each episode's time.
    :param last_arrival_s: ``(B, G)`` each goal's last accepted arrival, s; updated in place for the goals that
        accept one.
    :param interval_s: ``(B, G)`` each goal's metering interval, s.
    :returns: ``(M,)`` the aircraft that arrive.
    """
    arrived = np.zeros(ready.shape[0], dtype=bool)
    if not ready.any():
        return arrived
    goals = last_arrival_s.shape[1]
    for k in np.unique(key[ready]):
        b, g = divmod(int(k), goals)
        if now_s[b] - last_arrival_s[b, g] < interval_s[b, g] - 1e-9:
            continue
        candidates = np.flatnonzero(ready & (key == k))
        arrived[candidates if interval_s[b, g] <= 0.0 else candidates[np.argmin(dist[candidates])]] = True
        last_arrival_s[b, g] = now_s[b]
    return arrived


def metering_wait(goal: np.ndarray, env_of: np.ndarray, interval_s: np.ndarray, last_arrival_s: np.ndarray,
                  time_s: np.ndarray) -> np.ndarray:
    """``(M,)`` per aircraft, the time until its goal (``goal`` ``(M,)``, -1 for none yet) accepts the next arrival,
    over the goal's interval, in ``[0, 1]``; 0 for an unmetered goal.

    :param env_of: ``(M,)`` each aircraft's episode; ``time_s`` ``(M,)`` its episode's time.
    """
    interval = interval_s[env_of, np.maximum(goal, 0)]
    metered = (goal >= 0) & (interval > 0)
    if not metered.any():
        return np.zeros(goal.shape[0])
    free_at = last_arrival_s[env_of, np.maximum(goal, 0)] + interval
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(metered, clamp((free_at - time_s) / interval, 0.0, 1.0), 0.0)


def goal_clocks(interval_s: np.ndarray, last_arrival_s: np.ndarray, now_s: np.ndarray) -> np.ndarray:
    """``(B, G)`` per episode and goal, the time until it accepts the next arrival, over its interval; 0 unmetered.

    :param now_s: ``(B,)`` each episode's time.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        clock = clamp((last_arrival_s + interval_s - now_s[:, None]) / interval_s, 0.0, 1.0)
    return np.where(interval_s > 0, clock, 0.0)
