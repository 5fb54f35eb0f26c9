"""classify (analyze/classify.py) with several obstacles, other shapes, slopes."""

import math

import numpy as np

from climb.analyze.classify import ObstacleTrack, classify

L, W = 0.47, 0.33
N = 200
T = np.linspace(0.0, 10.0, N)
Q_LEVEL = np.tile([0.0, 0.0, 0.0, 1.0], (N, 1))


def _robot(x_end):
    xyz = np.zeros((N, 3))
    xyz[:, 0] = np.linspace(0.0, x_end, N)
    return xyz


def _sphere(x_start, x_end, y=0.0):
    xyz = np.zeros((N, 3))
    xyz[:, 0] = np.linspace(x_start, x_end, N)
    xyz[:, 1] = y
    xyz[:, 2] = 0.05
    return ObstacleTrack("sphere", "sphere", (0.1, 0.1, 0.1), xyz, Q_LEVEL.copy(), 0.0)


def test_every_obstacle_in_the_path_must_be_behind():
    rob = _robot(0.6)
    first, ahead = _sphere(0.21, 0.0), _sphere(0.9, 0.9)
    ahead = ObstacleTrack("obstacle_1", "sphere", ahead.size_m, ahead.xyz, ahead.q, 0.0)
    out = classify(T, rob, Q_LEVEL, [first, ahead], length_m=L, width_m=W, slope_deg=0.0,
                   complete=True)
    assert out.outcome == "slid" and out.failure_mode == "sphere_ahead" and out.obstacle == "obstacle_1"
    # an obstacle that never was in the path does not count
    off = _sphere(0.9, 0.9, y=0.6)
    off = ObstacleTrack("obstacle_1", "sphere", off.size_m, off.xyz, off.q, 0.0)
    out = classify(T, rob, Q_LEVEL, [first, off], length_m=L, width_m=W, slope_deg=0.0, complete=True)
    assert out.outcome == "climbed"


def test_carried_back_with_the_obstacle_is_not_a_climb():
    """The obstacle ends behind the robot only because both went backward (downhill)."""
    rob, sph = _robot(-1.0), _sphere(0.21, -1.5)  # 1 m back > carried_back_m
    out = classify(T, rob, Q_LEVEL, [sph], length_m=L, width_m=W, slope_deg=0.0, complete=True)
    assert out.outcome == "carried_back" and out.failure_mode is None


def test_a_log_across_the_path_counts_its_length_along_x():
    """A 0.3 m log at 60 deg from the robot's y axis reaches 0.155 m forward of its centre:
    with its centre 0.05 m behind the rear edge it still lies under the robot."""
    xyz = np.zeros((N, 3))
    xyz[:, 0] = 0.21  # the log's centre stays where it started (world)
    xyz[:, 2] = 0.05
    a = math.radians(60.0)
    # body z (the axis) at 60 deg from the robot's y axis: rotate x by -90 deg, then yaw 60
    qz = np.array([0.0, 0.0, math.sin(a / 2), math.cos(a / 2)])
    qx = np.array([-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)])
    x1, y1, z1, w1 = qz
    x2, y2, z2, w2 = qx
    q = np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                  w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])
    log = ObstacleTrack("sphere", "cylinder", (0.1, 0.1, 0.3), xyz, np.tile(q, (N, 1)), 0.0)
    rob_end = 0.21 + L / 2 + 0.05  # log centre 0.05 m behind the rear edge at the end
    out = classify(T, _robot(rob_end), Q_LEVEL, [log], length_m=L, width_m=W, slope_deg=0.0,
                   complete=True)
    assert out.outcome != "climbed"
    out = classify(T, _robot(rob_end + 0.2), Q_LEVEL, [log], length_m=L, width_m=W, slope_deg=0.0,
                   complete=True)
    assert out.outcome == "climbed"


def test_on_a_slope_tilt_and_height_are_taken_from_the_ground():
    """A robot sitting level on a 15 deg incline is upright and on the ground there."""
    a = math.radians(15.0)
    g = np.array([0.0, -math.sin(a / 2), 0.0, math.cos(a / 2)])
    q = np.tile(g, (N, 1))
    along = np.linspace(0.0, 0.7, N)
    rob = np.stack([along * math.cos(a), np.zeros(N), along * math.sin(a)], axis=1)
    s_along = np.linspace(0.21, -0.1, N)
    sxyz = np.stack([s_along * math.cos(a) - 0.05 * math.sin(a), np.zeros(N),
                     s_along * math.sin(a) + 0.05 * math.cos(a)], axis=1)
    sph = ObstacleTrack("sphere", "sphere", (0.1, 0.1, 0.1), sxyz, q.copy(), 0.0)
    out = classify(T, rob, q, [sph], length_m=L, width_m=W, slope_deg=15.0, complete=True)
    assert out.outcome == "climbed"
    flat = classify(T, rob, q, [sph], length_m=L, width_m=W, slope_deg=0.0, complete=True)
    assert flat.outcome != "climbed"  # seen from the world's vertical it is 15 deg tilted and high
