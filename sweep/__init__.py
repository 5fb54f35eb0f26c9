"""sweep: experiments (grids and random worlds of trials), run in parallel and resumably,
then handed to analyze/ for the report.

Public API (imported on first use): `load_experiment`, `Experiment`, `paper_experiment`,
`run_sweep`, `LocalBackend`, `RayBackend`, `analyze_sweep`, `analyze_paper`.
"""

from typing import TYPE_CHECKING

from climb.lazy import lazy_exports

_HOME = {
    "load_experiment": "climb.sweep.experiment",
    "Experiment": "climb.sweep.experiment",
    "paper_experiment": "climb.sweep.experiment",
    "run_sweep": "climb.sweep.runner",
    "LocalBackend": "climb.sweep.backends",
    "RayBackend": "climb.sweep.backends",
    "analyze_sweep": "climb.sweep.analysis",
    "analyze_paper": "climb.sweep.analysis",
}
__all__ = ["Experiment", "LocalBackend", "RayBackend", "analyze_paper", "analyze_sweep",
           "load_experiment", "paper_experiment", "run_sweep"]
if TYPE_CHECKING:  # the checker sees the names themselves, so a misspelt one fails lint
    from climb.sweep.analysis import analyze_paper, analyze_sweep
    from climb.sweep.backends import LocalBackend, RayBackend
    from climb.sweep.experiment import Experiment, load_experiment, paper_experiment
    from climb.sweep.runner import run_sweep
else:
    __getattr__, __dir__ = lazy_exports(__name__, _HOME)
