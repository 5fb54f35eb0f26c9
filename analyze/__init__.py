"""analyze: recordings -> outcomes, region entry times, metrics -> trials table; every
table and figure of the reports.

Data flow::

    *.mcap --read_trial (once, only the topics needed)--> raw JSON bytes per topic
       --frames (polars decodes each topic column-wise in Rust)--> DataFrames
       --classify (outcome, failure mode) / regions (D2, D1 ∩ D2, S < 0)--> one row
    rows of a folder (process pool) --batch--> polars DataFrame --report--> trials.parquet,
       trials.csv, summary.md, report.html, figures/*.png

Public API (imported on first use; nothing here imports pybullet): `analyze_paths`,
`analyze_recording`, `write_report`, `Section`, `ClassifyConfig`, `wilson_interval`.
"""

from typing import TYPE_CHECKING

from climb.lazy import lazy_exports

_HOME = {
    "analyze_paths": "climb.analyze.batch",
    "analyze_recording": "climb.analyze.metrics",
    "write_report": "climb.analyze.report",
    "Section": "climb.analyze.document",
    "ClassifyConfig": "climb.analyze.classify",
    "wilson_interval": "climb.analyze.stats",
}
__all__ = ["ClassifyConfig", "Section", "analyze_paths", "analyze_recording",
           "wilson_interval", "write_report"]
if TYPE_CHECKING:  # the checker sees the names themselves, so a misspelt one fails lint
    from climb.analyze.batch import analyze_paths
    from climb.analyze.classify import ClassifyConfig
    from climb.analyze.document import Section
    from climb.analyze.metrics import analyze_recording
    from climb.analyze.report import write_report
    from climb.analyze.stats import wilson_interval
else:
    __getattr__, __dir__ = lazy_exports(__name__, _HOME)
