"""What a report's sections know besides the trials: the `ReportContext` (title,
provenance, the experiment a sweep ran, the Fig. 11 choice, how a recording is read,
extra sections) and `SweepDesign`, the experiment as the sections read it.

Each section of `analyze.report.SECTIONS` is a function ``(trials, context) ->
Section | None``; it decides itself whether it applies. Results two of them need (the
agreement with the paper, the verdict over the prior, ...) are computed once per report
through `ReportContext.once`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, TypeVar

import polars as pl

from climb.analyze.document import Section
from climb.analyze.sequential import StopSpec
from climb.analyze.pooling import Pooling, pooling
from climb.config import TrialConfig
from climb.provenance import Provenance

T = TypeVar("T")
DEFAULT_TITLE = "climb: trial analysis"


@dataclass(frozen=True)
class SweepDesign:
    """The experiment behind a sweep's report (sweep/analysis.py builds it from its
    `Experiment`; it is also a `analyze.tables.SweptDesign`)."""

    name: str
    source: str
    description: str
    n_trials: int
    base: TrialConfig
    grids: tuple[Mapping[str, Sequence[Any]], ...]
    swept_fields: list[str]
    sampled_fields: tuple[str, ...] = ()
    """The [random] fields (drawn per world)."""
    samples: int | None = None
    """The number of sampled worlds of a [random] experiment (None: a grid)."""
    uncertainty: bool = False
    """An uncertainty experiment: the paper's grid in every sampled model."""
    paper: bool = False
    """`climb paper`: the paper's own grid."""
    prior: Mapping[str, str] = field(default_factory=dict)
    """field -> its distribution as written in [random]."""
    stop: StopSpec | None = None
    """The [stop] table of a sequential design (analyze/sequential.py), None without."""

    @property
    def grid_fields(self) -> list[str]:
        """The fields listed in the [grid] tables, in order."""
        return list(dict.fromkeys(f for g in self.grids for f in g))

    def header(self) -> str:
        """One sentence on the experiment (the report's lead)."""
        what = (f"{self.samples} sampled models" if self.uncertainty else
                f"{self.samples} sampled worlds" if self.samples is not None else
                f"swept {', '.join(self.swept_fields)}")
        if self.stop is not None:
            what += (f", run in looks of {self.stop.batch} until decided (at most "
                     f"{self.stop.max_worlds}: [stop])")
        return (f"Experiment {self.name!r} ({self.source}): {self.n_trials} trials, {what}. "
                f"{self.description}").strip()


@dataclass
class ReportContext:
    """Everything a section reads besides the trials (see the module docstring)."""

    trials: pl.DataFrame
    """The trials as the sections show them (each strategy under its short name)."""
    title: str = DEFAULT_TITLE
    provenance: Provenance | None = None
    design: SweepDesign | None = None
    fig11_files: tuple[str, ...] | None = None
    """Recordings to draw Fig. 11 for (None: the fa trials at y0 = -0.1425, at most 3)."""
    read_recording: Callable[[str], Any] | None = None
    """How a Fig. 11 trial's `file` is read (None: `climb.trialfile.read_trial`)."""
    extra: tuple[Section, ...] = ()
    """Sections appended at the end (the ROS 2 bags' notes)."""
    _memo: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def once(self, key: str, make: Callable[[], T]) -> T:
        """`make()`, computed once per report and shared by the sections and the verdict."""
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    @property
    def sampled_fields(self) -> tuple[str, ...]:
        return self.design.sampled_fields if self.design is not None else ()

    @cached_property
    def pooling(self) -> Pooling:
        """Which varying fields split the tables and which they pool (analyze.pooling)."""
        return pooling(self.trials, self.sampled_fields)
