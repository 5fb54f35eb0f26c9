"""`robust`: the built-in member of the strategy family `ClimbFamily` (climb/strategies/family.py)
that a `climb tune` study chose; its own module, so that the family's code, which a study's
fingerprint hashes, stays the same when the winner's parameters are written here.

`robust_contacts` (registered, not a built-in) is the same strategy without the sphere's
centre: it reads contacts, P2 and the time only (issue 23 asks for the variant because a
real robot senses contacts and tilt more easily than where the sphere is). `robust_wide`
(registered, not a built-in) is the winner of the widened family's study (issue 32).
"""

from __future__ import annotations

from dataclasses import replace

from climb.strategies.family import ClimbFamily, FamilyParams

__all__ = ["Robust", "RobustContacts", "RobustWide"]


class Robust(ClimbFamily):
    """`edge_steer` plus a recovery: back off the sphere when it lies near the centre line.

    Candidate #1 of the study ``data/tune/robust`` (``climb tune data/experiments/tune.toml
    --trials 60 --workers 2 --out data/tune/robust``, main at 9b12b6b, stopped after the
    candidates docs/tuning.md lists; its best; the tuning file's first [[candidates]]
    table): on the 60 tuning worlds x 3 engines it climbed 115/180 (63.9 %) against the
    family's defaults' (= `edge_steer`) 95/180.

    What it does (docs/strategies.md, "`robust`"): `edge_steer`'s steering (the sphere's side
    at v, the other track at v/2 while |y| < 0.06 m, at most 3 s; then both forward), and,
    from t = 0, whenever the sphere has stayed within 0.06 m of the centre line for 0.5 s
    (the "carried" test with ``stuck_dx_m = 0.2``, which any sphere that has not passed
    under the robot fails), at most twice: both tracks back at v for 3 s, which takes the
    robot off the sphere it rides (the rolling treadmill of docs/engines.md), a turn on
    the spot for 0.8 s that moves the sphere toward its side's crawler edge, and 1.5 s of
    re-approach with that track at v and the other at v/2; then the steering again. It
    reads ``t_s``, ``sphere_contact``, ``p2_robot`` and ``sphere_robot`` (the sphere's
    centre, only where P2 is missing), not S.
    """

    PARAMS = replace(FamilyParams(), recoveries=2, stuck_s=0.5, stuck_dx_m=0.2,
                     carried_band_m=0.06, recover_after_s=0.0, backoff_s=3.0, turn_s=0.8,
                     approach_s=1.5)


class RobustContacts(Robust):
    """`robust` without the sphere's centre (``use_sphere_centre = False``): where P2 is
    missing it drives forward instead of steering on the sphere's position."""

    PARAMS = replace(Robust.PARAMS, use_sphere_centre=False)


class RobustWide(Robust):
    """The winner of the widened family's study (issue 32): `robust`'s recovery with longer
    phases, not the partial recovery the widening added.

    Candidate #73 of ``data/tune/wide`` (``climb tune data/experiments/tune-wide.toml
    --workers 2``, main at 960419e; docs/tuning.md, "The widened family"), its parameters
    rounded to two decimals: on the study's 40 worlds x 3 engines it climbed 91/120 against
    `robust`'s 88/120. It backs off at 0.98 v for 3.58 s whenever the sphere has stayed within
    0.12 m of the centre line for 0.78 s (at most twice), turns for 0.94 s and re-approaches
    for 2.76 s with the outer track at 0.97 v and the inner at 0.68 v; it steers for at most
    2.23 s and pushes at the edge for at most 3.46 s. Whether it replaces `robust`:
    docs/strategies.md, "The widened family" (measured on the evaluation worlds).
    """

    PARAMS = replace(Robust.PARAMS, steer_max_s=2.23, edge_max_s=3.46, stuck_s=0.78,
                     carried_band_m=0.12, backoff_s=3.58, backoff_speed=0.98, turn_s=0.94,
                     turn_speed=0.97, approach_s=2.76, approach_outer=0.97, approach_inner=0.68)
