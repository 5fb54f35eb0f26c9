"""An example strategy in its own file: `climb record --strategy examples/my_strategies.py:Cautious`.

Nothing here is part of the climb package; the file only imports the public strategy API.
`Cautious` is the paper's idea done slowly: pivot the sphere toward the right edge at half
speed, push it rearward into the grouser band, and drive over once the robot starts to
tip (S < 0). It is a starting point to edit, not a tuned strategy.
"""

from climb.strategy import Command, Observation


class Cautious:
    """The paper's Fig. 7 at a fraction of the configured speed v."""

    def __init__(self, config):
        # Constructed once per trial with the resolved TrialConfig.
        self.v = config.control.omega_rad_s          # the configured v, rad/s (the limit)
        self.slow = 0.5 * self.v
        self.right_edge_m = -config.robot.width_m / 2  # the right crawler's outer edge (y)

    def step(self, obs: Observation) -> Command:
        # Called once per control step; must return a Command.
        if obs.s_rad is None:                          # a contact point is missing
            return Command(0, self.v, self.v, "S undefined: drive forward")
        if obs.s_rad < 0:                              # tipping onto the left crawler
            return Command(3, self.v, self.v, f"S = {obs.s_rad:.3f} < 0: drive over")
        if not obs.in_d2:                              # sphere not yet in the right band
            return Command(1, -self.slow, 0.0, "pivot: move the sphere toward the right edge")
        return Command(2, 0.0, self.slow, "right track: move the sphere rearward")


class NotAStrategy:
    """No step(): loading it fails with a one-line error (used by the tests)."""

    def __init__(self, config):
        pass
