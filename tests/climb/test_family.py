"""The tuned strategy family (climb/strategies/family.py) on synthetic Observations: pure functions,
no engine. With the defaults it drives as edge_steer; each behaviour it adds (the paper's
motions, the time budget, rocking, backing off, turning, re-approaching) is switched on by
its parameters, and the variant without the sphere's centre reads contacts only."""

from __future__ import annotations

import pytest

from climb.strategies.builtin import EdgeSteer
from climb.config import TrialConfig
from climb.errors import StrategyError
from climb.strategies.family import ClimbFamily, FamilyParams, fields_used
from climb.strategies.robust import Robust
from climb.strategy import BUILTIN, Observation, RobotFrame, load_strategy

CFG = TrialConfig()
V = CFG.control.omega_rad_s


def obs(t=0.0, p2=(0.1, -0.02), contact=True, centre=None, s=0.3):
    centre = centre if centre is not None else (p2[0], p2[1], -0.04) if p2 else (0.1, 0.0, -0.04)
    return Observation(t_s=t, frame=RobotFrame((0, 0, 0), (0, 0, 0, 1)), com=(0, 0, 0.05),
                       p1=(-0.2, 0.15, 0), p2=(p2[0], p2[1], 0) if p2 else None,
                       p3=(-0.2, -0.15, 0), p1_robot=(-0.2, 0.15), p2_robot=p2,
                       p3_robot=(-0.2, -0.15), p_robot=(0, 0), s_rad=s, theta_rad=(),
                       in_d2=False, in_d1=False, tilt_rad=0.1, sphere_robot=centre,
                       sphere_contact=contact)


def speeds(cmd):
    return (round(cmd.c_left_rad_s, 9), round(cmd.c_right_rad_s, 9))


def test_defaults_drive_as_edge_steer():
    fam, ref = ClimbFamily(CFG), EdgeSteer(CFG)
    seq = ([obs(t=0.05 * i, p2=(0.15 - 0.002 * i, -0.01 - 0.002 * i)) for i in range(40)]
           + [obs(t=2.0 + 0.05 * i, p2=None, contact=i % 3 != 0, centre=(0.05, 0.04, -0.04))
              for i in range(20)]
           + [obs(t=3.0 + 0.05 * i, p2=(0.0, 0.05)) for i in range(80)])
    for o in seq:
        assert speeds(fam.step(o)) == speeds(ref.step(o)), o.t_s


def test_robust_is_a_builtin_member_of_the_family_with_the_studys_parameters():
    from pathlib import Path

    from climb.strategies.robust import RobustContacts
    from climb.tune.spec import load_tuning

    assert BUILTIN["robust"] == "climb.strategies.robust:Robust"
    assert load_strategy("robust").cls is Robust
    assert load_strategy("family").cls is ClimbFamily
    # its docstring names the tuning file's first [[candidates]] table: the same parameters
    spec = load_tuning(Path(__file__).resolve().parents[2] / "data/experiments/tune.toml")
    assert "first [[candidates]]" in Robust.__doc__ and "data/tune/robust" in Robust.__doc__
    assert {k: getattr(Robust.PARAMS, k) for k in spec.candidates[0]} == spec.candidates[0]
    assert "robust_contacts" not in BUILTIN and load_strategy("robust_contacts").cls is RobustContacts
    assert fields_used(RobustContacts.PARAMS) == ["t_s", "sphere_contact", "p2_robot"]
    assert "sphere_robot" in fields_used(Robust.PARAMS)


def test_robust_backs_off_a_sphere_near_the_centre_line_and_leaves_one_at_the_edge():
    r = Robust(CFG)
    seq = [(round(t, 2), r.step(obs(t=t, p2=(0.12, 0.01)))) for t in [i / 20 for i in range(140)]]
    motions = {t: c.motion for t, c in seq}
    assert motions[0.0] == 1 and motions[0.45] == 1           # edge_steer's steering first
    assert {motions[t] for t in (0.55, 2.0, 3.45)} == {5}      # carried 0.5 s: back off 3 s
    assert speeds(dict(seq)[2.0]) == (-V, -V)
    assert motions[3.6] == 6 and motions[4.5] == 7              # turn 0.8 s, re-approach 1.5 s
    left, right = speeds(dict(seq)[3.6])
    assert left == V and right == -V                            # sphere on the left: turn right
    assert motions[5.9] == 1                                    # then steering again
    edge = Robust(CFG)
    assert {edge.step(obs(t=i / 20, p2=(0.12, 0.1))).motion for i in range(100)} == {2, 3}


def test_the_constructor_takes_and_checks_the_parameters():
    assert ClimbFamily(CFG, steer_inner=-1.0).p.steer_inner == -1.0
    with pytest.raises(StrategyError, match="steer_inner = 2.0: outside"):
        ClimbFamily(CFG, steer_inner=2.0)
    with pytest.raises(StrategyError, match="unknown parameter.*steer_iner"):
        ClimbFamily(CFG, steer_iner=0.0)
    with pytest.raises(StrategyError, match="recoveries = 1.5: must be int"):
        ClimbFamily(CFG, recoveries=1.5)


def test_the_paper_motions_are_members():
    # Motion 1 (pivot: c_l = -v, c_r = 0) while the sphere is right of centre, Motion 2
    # (c_r = v, c_l = 0) once it is at the right edge, Motion 3 when S < 0.
    fam = ClimbFamily(CFG, steer_outer=0.0, steer_inner=-1.0, edge_outer=1.0, edge_inner=0.0,
                      steer_band_m=0.08, use_force_angle=True, s_over_rad=0.0, m3_hold_s=0.5)
    c = fam.step(obs(t=0.0, p2=(0.1, -0.02)))
    assert (c.motion, speeds(c)) == (1, (-V, 0.0))
    c = fam.step(obs(t=0.1, p2=(0.1, -0.09)))
    assert (c.motion, speeds(c)) == (2, (0.0, V))
    c = fam.step(obs(t=0.2, p2=(0.1, -0.02), s=-0.05))
    assert (c.motion, speeds(c)) == (3, (V, V))
    assert fam.step(obs(t=0.6, p2=(0.1, -0.02))).motion == 3      # held m3_hold_s
    assert fam.step(obs(t=0.8, p2=(0.1, -0.02))).motion == 1      # hold over


def test_the_time_budget_ends_everything_but_driving_forward():
    fam = ClimbFamily(CFG, give_up_s=2.0, steer_max_s=10.0)
    assert fam.step(obs(t=1.9)).motion == 1
    c = fam.step(obs(t=2.0))
    assert (c.motion, speeds(c)) == (3, (V, V)) and "give_up_s" in c.reason


def carried_run(fam, t_end=6.0, dt=0.1, p2=(0.05, -0.01)):
    """A robot carried by a sphere that stays put under it near the centre line."""
    out, t = [], 0.0
    while t < t_end:
        c = fam.step(obs(t=round(t, 6), p2=p2))
        out.append((round(t, 6), c.motion, speeds(c)))
        t += dt
    return out


def test_a_carried_robot_rocks_backs_off_turns_and_reapproaches():
    fam = ClimbFamily(CFG, recoveries=1, stuck_s=1.0, stuck_dx_m=0.02, recover_after_s=0.5,
                      carried_band_m=0.06, rock_cycles=1, rock_period_s=0.4, rock_speed=0.5,
                      backoff_s=0.5, backoff_speed=1.0, turn_s=0.3, turn_speed=1.0,
                      turn_outward=True, approach_s=0.5, approach_inner=0.2, steer_max_s=0.0)
    run = carried_run(fam)
    motions = [m for _, m, _ in run]
    first = motions.index(4)
    assert run[first][0] == pytest.approx(1.5)     # carried after 0.5 s + 1.0 s of no progress
    assert motions[first:first + 13] == [4] * 4 + [5] * 5 + [6] * 3 + [7]
    by_motion = {m: s for _, m, s in run[first:]}
    assert run[first][2] == (0.5 * V, 0.5 * V) and run[first + 2][2] == (-0.5 * V, -0.5 * V)
    assert by_motion[5] == (-V, -V)
    # the sphere is on the right (y < 0): outward is a turn to the left (CCW: c_r > c_l)
    assert by_motion[6] == (-V, V)
    assert by_motion[7] == (round(0.2 * V, 9), V)          # outer (right) track at v, inner 0.2 v
    assert motions.count(5) == 5 and 4 not in motions[first + 13:]   # one recovery only


def test_turn_inward_and_the_left_side_mirror():
    fam = ClimbFamily(CFG, recoveries=1, stuck_s=0.5, recover_after_s=0.0, rock_cycles=0,
                      backoff_s=0.0, turn_s=0.3, turn_outward=False, approach_s=0.0)
    run = carried_run(fam, t_end=2.0, p2=(0.05, 0.01))   # sphere left of centre
    assert {s for _, m, s in run if m == 6} == {(-V, V)}  # inward for the left: turn left
    assert 5 not in {m for _, m, _ in run} and 7 not in {m for _, m, _ in run}


def test_no_recovery_while_the_sphere_moves_rearward_or_is_off_centre():
    fam = ClimbFamily(CFG, recoveries=3, stuck_s=0.5, recover_after_s=0.0)
    moving = [fam.step(obs(t=0.1 * i, p2=(0.2 - 0.01 * i, -0.01))).motion for i in range(30)]
    assert not set(moving) & {4, 5, 6, 7}
    fam = ClimbFamily(CFG, recoveries=3, stuck_s=0.5, recover_after_s=0.0, carried_band_m=0.05)
    off = [fam.step(obs(t=0.1 * i, p2=(0.05, -0.07))).motion for i in range(30)]
    assert not set(off) & {4, 5, 6, 7}


def test_without_the_sphere_centre_it_reads_contacts_only():
    with_c = ClimbFamily(CFG)
    without = ClimbFamily(CFG, use_sphere_centre=False)
    o = obs(t=0.0, p2=None, contact=True, centre=(0.1, -0.03, -0.04))
    assert with_c.step(o).motion == 1                 # steers on the centre
    c = without.step(o)
    assert (c.motion, speeds(c)) == (0, (V, V)) and "no P2" in c.reason
    assert "sphere_robot" not in fields_used(without.p)
    assert fields_used(FamilyParams(use_force_angle=True))[-2:] == ["sphere_robot", "s_rad"]


def test_a_partial_backoff_ends_with_the_front_on_the_sphere_and_the_rest_keeps_its_durations():
    kw = dict(recoveries=1, stuck_s=0.5, stuck_dx_m=0.2, recover_after_s=0.0, backoff_s=3.0,
              turn_s=0.5, approach_s=0.5, steer_max_s=0.0)
    full = ClimbFamily(CFG, **kw)
    part = ClimbFamily(CFG, backoff_until_x_m=0.17, **kw)
    # carried at 0.5 s; while backing off the sphere moves forward in the robot frame
    def o(i):
        t = 0.05 * i
        x = 0.10 if t < 0.5 else min(0.10 + 0.1 * (t - 0.5), 0.3)
        return obs(t=t, p2=(x, -0.01))
    m_full = [full.step(o(i)).motion for i in range(120)]
    m_part = [part.step(o(i)).motion for i in range(120)]
    assert m_full.count(5) == 60                       # 3 s of back-off
    start = m_part.index(5)
    # x reaches 0.17 m at t = 1.2 s: the back-off ends there, then 0.5 s turn, 0.5 s approach
    assert m_part[start:].index(6) * 0.05 == pytest.approx(1.2 - 0.5, abs=0.051)
    assert m_part.count(6) == m_full.count(6) == 10 and m_part.count(7) == m_full.count(7) == 10
    # the early end does not fire where the sphere no longer touches the robot
    off = ClimbFamily(CFG, backoff_until_x_m=0.17, **kw)
    m_off = [off.step(obs(t=0.05 * i, p2=(0.1 if i < 12 else 0.25, -0.01), contact=i < 12)).motion
             for i in range(120)]
    assert m_off.count(5) == 60


def test_a_backoff_until_release_and_a_turn_until_the_sphere_is_under_an_edge():
    kw = dict(recoveries=1, stuck_s=0.5, stuck_dx_m=0.2, recover_after_s=0.0, backoff_s=3.0,
              turn_s=2.0, approach_s=0.5, steer_max_s=0.0)
    fam = ClimbFamily(CFG, backoff_until_release=True, turn_until_y_m=0.1, **kw)
    ms = []
    for i in range(120):
        t = 0.05 * i
        contact = not 1.0 <= t < 1.5          # off the sphere during 1.0-1.5 s
        y = -0.01 if t < 1.5 else -0.01 - 0.1 * (t - 1.5)   # the turn moves it out
        ms.append(fam.step(obs(t=t, p2=(0.1, y), contact=contact)).motion)
    start = ms.index(5)
    assert ms[start:].index(6) * 0.05 == pytest.approx(0.5, abs=0.051)   # released at 1.0 s
    turn = ms.count(6) * 0.05
    assert turn < 2.0 and turn == pytest.approx(0.9 + 0.5, abs=0.11)    # |y| = 0.1 at 2.4 s


def test_the_reapproach_outer_track_and_the_new_defaults_leave_robust_as_it_was():
    fam = ClimbFamily(CFG, recoveries=1, stuck_s=0.5, recover_after_s=0.0, backoff_s=0.0,
                      turn_s=0.0, approach_s=1.0, approach_outer=0.4, approach_inner=0.1)
    run = carried_run(fam, t_end=2.0)
    assert {s for _, m, s in run if m == 7} == {(round(0.1 * V, 9), round(0.4 * V, 9))}
    p = FamilyParams()
    assert (p.backoff_until_x_m, p.backoff_until_release, p.turn_until_y_m,
            p.approach_outer) == (0.0, False, 0.0, 1.0)
    assert Robust.PARAMS.backoff_until_x_m == 0.0 and Robust.PARAMS.approach_outer == 1.0


def test_robust_wide_is_registered_not_built_in_and_is_robusts_recovery_with_longer_phases():
    from climb.strategies.robust import RobustWide

    assert "robust_wide" not in BUILTIN and load_strategy("robust_wide").cls is RobustWide
    p = RobustWide.PARAMS
    assert (p.recoveries, p.recover_after_s, p.stuck_dx_m) == (2, 0.0, 0.2)   # robust's
    assert (p.backoff_until_x_m, p.backoff_until_release, p.turn_until_y_m) == (0.0, False, 0.0)
    assert "#73" in RobustWide.__doc__ and "data/tune/wide" in RobustWide.__doc__
    fam = RobustWide(CFG)
    run = carried_run(fam, t_end=9.0, p2=(0.05, -0.01))
    motions = [m for _, m, _ in run]
    first = motions.index(5)
    backoff = motions[first:].index(6)                 # the first back-off, in 0.1 s steps
    assert backoff == pytest.approx(36, abs=1)          # 3.58 s
    assert {s for _, m, s in run if m == 7} == {(round(0.68 * V, 9), round(0.97 * V, 9))}
