"""The independent two-impulse search (neoflyby.diagnostics.independent_two_impulse; issue 33) against flights and
flybys built by hand, not against the design stage."""
import numpy as np
import pandas as pd
import pytest

from neoflyby.constants import GM_EMB, GM_SUN
from neoflyby.diagnostics import independent_search as I
from neoflyby.diagnostics import independent_two_impulse as T

S0 = np.array([0.99, 0.0, 1e-3, 0.0, 8e-3, 0.0])   # a synodic state near L1 (non-dimensional)


@pytest.fixture(scope="module")
def u():
    return I.Units(GM_SUN, GM_EMB)


def test_a_flight_with_a_zero_second_impulse_is_the_single_impulse_flight(u):
    """The leg splitting: two legs with dv2 = 0 land where one leg of the whole flight time lands (the same
    right-hand side and integrator, different step sequences): within 1 km after 120 days, whatever the split
    fraction."""
    s0 = S0
    dv = np.array([[3e-4, -2e-4, 1e-4]] * 3)
    tau = np.full(3, 120.0 / u.T_d)
    one = I.propagate_to(u.mu, s0, dv, tau, 1e-12)
    two = T.fly_two(u.mu, s0, dv, np.array([0.2, 0.5, 0.9]), np.zeros((3, 3)), tau, 1e-12)
    assert np.max(np.linalg.norm(two[:, :3] - one[:, :3], axis=1)) * u.L < 1.0


def test_local_solve_recovers_a_known_two_impulse_flyby(u):
    """A target placed where a known two-impulse flight (6 m/s, then 15 m/s at 40 % of 100 days) arrives, the
    'asteroid' crossing it at 5 km/s: SLSQP from a start 2-3 m/s and 2 days off reaches a flyby within 1 km at
    no more than the known 21 m/s."""
    s0 = S0
    kms = 1e-3 / u.V
    dv1 = np.array([6.0, 0.0, 0.0])
    dv2 = np.array([0.0, 9.0, 12.0])
    tau_d, f2 = 100.0, 0.4
    hit = T.fly_two(u.mu, s0, dv1[None] * kms, np.array([f2]), dv2[None] * kms, np.array([tau_d / u.T_d]), 1e-12)[0, :3]
    t_enc = 2460100.0
    t = t_enc + np.arange(-40, 40, 1 / 6)
    vel = np.array([0.3, -1.0, 0.2]) / np.linalg.norm([0.3, -1.0, 0.2]) * (5.0 / u.V) * (86400 / u.T_s)
    tr = I.Track(t, hit[None, :] + (t - t_enc)[:, None] * vel[None, :], np.repeat(vel[None, :], len(t), axis=0))
    leg = T.Leg(s0, tr, u, 150.0)
    x0 = np.array([*(dv1 + [2.0, 1.0, 0.0]), 0.45, *(dv2 + [0.0, -3.0, 2.0]), tau_d - 2.0, 1.5])
    r = T.local_solve(leg, x0, t_enc, 100.0)
    assert r["miss_km"] < 1.0, r
    assert r["dv_ms"] <= 21.0 + 1e-3, r
    assert r["tof_days"] <= 150.0


def test_midcourse_starts_meet_the_track_with_the_first_impulse_held(u):
    """From a coarse trajectory that passes 0.0005 au (75,000 km) from a straight track, the mid-course Newton on dv2
    alone closes the miss to below 10 km at 50 % and 70 % of the flight (at 30 %, 24 days after departure, it
    need not: that start stays one, with its miss)."""
    s0 = S0
    kms = 1e-3 / u.V
    dv1 = np.array([[4.0, 3.0, -2.0]]) * kms
    tau = 80.0 / u.T_d
    end = I.propagate_to(u.mu, s0, dv1, np.array([tau]), 1e-12)[0, :3]
    t_enc = 2460000.0
    t = t_enc + np.arange(-40, 40, 1 / 6)
    vel = np.array([1.0, 0.5, -0.2]) * (3.0 / u.V) * (86400 / u.T_s) / np.linalg.norm([1.0, 0.5, -0.2])
    off = np.array([0.0, 0.0, 0.0005])
    tr = I.Track(t, (end + off)[None, :] + (t - t_enc)[:, None] * vel[None, :], np.repeat(vel[None, :], len(t), axis=0))
    rows = pd.DataFrame({"dvx": dv1[:, 0], "dvy": dv1[:, 1], "dvz": dv1[:, 2], "tau_d": [80.0], "t_enc_jd": [t_enc]})
    st = T.midcourse_starts(T.Leg(s0, tr, u, 150.0), rows, (0.3, 0.5, 0.7))
    assert len(st) == 3 and (st["miss_km"].to_numpy()[1:] < 10.0).all(), st
    assert np.allclose(st[["x0", "x1", "x2"]].to_numpy(), dv1 / kms) and np.allclose(st["x7"], 80.0)


def test_a_stored_design_flown_here_meets_its_track_and_a_perturbed_one_does_not(u):
    """``fly_stage_design`` reads a stage-style row (synodic impulses in m/s, second-impulse day, TOF, encounter
    TDB JD): a known two-impulse flight placed on a straight track is met within 1 m; the same row with the
    second impulse 0.1 m/s off misses by more than 100 km; a one-impulse row (NaN second impulse) flies as
    the single-leg flight."""
    kms = 1e-3 / u.V
    dv1, dv2, tau_d, f2 = np.array([6.0, 0.0, 0.0]), np.array([0.0, 9.0, 12.0]), 100.0, 0.4
    hit = T.fly_two(u.mu, S0, dv1[None] * kms, np.array([f2]), dv2[None] * kms, np.array([tau_d / u.T_d]), 1e-12)[0, :3]
    t_enc = 2460100.0
    t = t_enc + np.arange(-40, 40, 1 / 6)
    vel = np.array([0.0, -1.0, 0.0]) * (5.0 / u.V) * (86400 / u.T_s)
    tr = I.Track(t, hit[None, :] + (t - t_enc)[:, None] * vel[None, :], np.repeat(vel[None, :], len(t), axis=0))
    row = {**{f"dv1_syn_{a}_ms": v for a, v in zip("xyz", dv1)}, **{f"dv2_syn_{a}_ms": v for a, v in zip("xyz", dv2)},
           "t_dv2_days": f2 * tau_d, "tof_days": tau_d, "encounter_tdb_jd": t_enc}
    assert T.fly_stage_design(row, S0, tr, u) < 1e-3
    assert T.fly_stage_design({**row, "dv2_syn_x_ms": 0.1}, S0, tr, u) > 100.0
    one = I.propagate_to(u.mu, S0, dv1[None] * kms, np.array([tau_d / u.T_d]), 1e-12)[0, :3]
    tr1 = I.Track(t, one[None, :] + (t - t_enc)[:, None] * vel[None, :], np.repeat(vel[None, :], len(t), axis=0))
    nan2 = {**row, **{f"dv2_syn_{a}_ms": np.nan for a in "xyz"}, "t_dv2_days": np.nan}
    assert T.fly_stage_design(nan2, S0, tr1, u) < 1e-3
    stage_one = {**row, **{f"dv2_syn_{a}_ms": 0.0 for a in "xyz"}, "t_dv2_days": np.nan}   # the stage's form
    assert T.fly_stage_design(stage_one, S0, tr1, u) < 1e-3
    with pytest.raises(ValueError, match="outside the flight"):
        T.fly_stage_design({**row, "t_dv2_days": tau_d}, S0, tr, u)
