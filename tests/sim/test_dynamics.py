import numpy as np
from scipy.integrate import solve_ivp

from corridorsb3.sim.config import AircraftConfig
from corridorsb3.sim.dynamics import integrate, scale_action

AC = AircraftConfig()


def _reference(state, omegas, accels, dt):
    """High-accuracy solution of eq. (1) with speed saturation, action held over each step."""
    traj = [np.array(state, float)]
    y = np.array(state, float)
    for w, a in zip(omegas, accels):
        def rhs(t, s, w=w, a=a):
            v = s[3]
            dv = a
            if (v >= AC.v_max_mps and a > 0) or (v <= AC.v_min_mps and a < 0):
                dv = 0.0
            return [v * np.cos(s[2]), v * np.sin(s[2]), w, dv]

        # Split the step at the saturation instant so the discontinuous rhs is integrated exactly.
        target = AC.v_max_mps if a >= 0 else AC.v_min_mps
        t_sat = np.clip((target - y[3]) / a, 0, dt) if a != 0 else dt
        for t0, t1 in ((0.0, t_sat), (t_sat, dt)):
            if t1 - t0 > 0:
                sol = solve_ivp(rhs, (t0, t1), y, rtol=1e-12, atol=1e-9, method="DOP853")
                y = sol.y[:, -1]
                y[3] = np.clip(y[3], AC.v_min_mps, AC.v_max_mps)
        traj.append(y.copy())
    return np.array(traj)


def test_matches_solve_ivp_over_an_episode():
    rng = np.random.default_rng(0)
    dt, steps = 1.0, 150
    worst = 0.0
    for trial in range(6):
        # Mix of extreme (bang-bang) and random admissible actions, which also hit both speed limits.
        if trial % 2:
            u = rng.choice([-1.0, 1.0], size=(steps, 2))
        else:
            u = rng.uniform(-1, 1, size=(steps, 2))
        omega, accel = scale_action(u, AC)
        s0 = [rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), rng.uniform(-np.pi, np.pi),
              rng.uniform(AC.v_min_mps, AC.v_max_mps)]
        ref = _reference(s0, omega, accel, dt)
        pos, hdg, spd = np.array([s0[:2]]), np.array([s0[2]]), np.array([s0[3]])
        for k in range(steps):
            pos, hdg, spd = integrate(pos, hdg, spd, omega[k:k + 1], accel[k:k + 1], dt, AC)
            worst = max(worst, float(np.hypot(*(pos[0] - ref[k + 1, :2]))))
        assert abs(spd[0] - ref[-1, 3]) < 1e-6
    assert worst < 1.0, f"position error {worst:.3g} m"
    # A first-order Euler step would be off by tens of metres; make sure we are far better than that.
    assert worst < 1e-2


def test_speed_saturates_and_never_reverses():
    pos, hdg, spd = np.zeros((2, 2)), np.zeros(2), np.array([AC.v_min_mps + 0.5, AC.v_max_mps - 0.5])
    omega = np.zeros(2)
    accel = np.array([AC.a_min_mps2, AC.a_max_mps2])
    for _ in range(20):
        pos, hdg, spd = integrate(pos, hdg, spd, omega, accel, 1.0, AC)
    assert spd[0] == AC.v_min_mps and spd[1] == AC.v_max_mps
    # Saturated at v_min, the aircraft still flies forwards at v_min.
    p2, _, _ = integrate(pos, hdg, spd, omega, accel, 1.0, AC)
    assert np.allclose(p2[:, 0] - pos[:, 0], [AC.v_min_mps, AC.v_max_mps])


def test_action_mapping_and_clipping():
    omega, accel = scale_action(np.array([[-1, -1], [1, 1], [0, 0], [5, -7]], float), AC)
    assert np.allclose(omega, [-AC.omega_max_radps, AC.omega_max_radps, 0, AC.omega_max_radps])
    assert np.allclose(accel, [AC.a_min_mps2, AC.a_max_mps2, 0.5, AC.a_min_mps2])


def test_turn_rate_limit_bounds_heading_change():
    pos, hdg, spd = np.zeros((1, 2)), np.zeros(1), np.array([50.0])
    omega, _ = scale_action(np.array([[10.0, 0.0]]), AC)
    _, hdg2, _ = integrate(pos, hdg, spd, omega, np.zeros(1), 1.0, AC)
    assert np.isclose(hdg2[0], AC.omega_max_radps)
