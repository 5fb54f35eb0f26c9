"""One exception root for the project, one subclass per package.

Every error a user can cause by an expected mistake (a bad config value, a file that is
not a recording, ...) is raised as a subclass of `ClimbError` with a one-line message that
names the file, field or value and says what to do. The CLI prints that line, never a
traceback. Third-party errors are translated with ``raise ... from``.
"""


class ClimbError(Exception):
    """Root of every error the project raises on purpose."""


class ConfigError(ClimbError):
    """A configuration value, key or file is invalid (names the field)."""


class TrialFileError(ClimbError):
    """A recording cannot be written or read (names the file)."""


class RecordError(ClimbError):
    """The simulator or recorder failed (record/)."""


class AnalyzeError(ClimbError):
    """An analysis failed (analyze/)."""


class ReplayError(ClimbError):
    """A replay failed (replay/)."""


class SweepError(ClimbError):
    """A sweep or experiment file is invalid or a sweep failed."""


class StrategyError(ClimbError):
    """A strategy cannot be loaded, built, or returned a bad command (names the strategy)."""


class Ros2Error(ClimbError):
    """A ROS 2 bag, its map file or an export failed (ros2/; names the bag, topic or key)."""


class TuneError(ClimbError):
    """A tuning file or a study is invalid, or a study cannot go on (tune/; names the file,
    field and value)."""


class CalibrateError(ClimbError):
    """A calibration's space file, data or study is invalid, or a calibration cannot go on
    (calibrate/; names the file, field and value)."""
