"""analyze: recordings -> outcomes, region entry times, metrics -> trials table and report.

Data flow::

    *.mcap --read_trial (once, only the topics needed)--> raw JSON bytes per topic
       --frames (polars decodes each topic column-wise in Rust)--> DataFrames
       --classify (outcome, failure mode) / regions (D2, D1 ∩ D2, S < 0)--> one row
    rows of a folder (process pool) --batch--> polars DataFrame --report--> trials.parquet,
       trials.csv, summary.md, report.html, figures/*.png

Public API: `analyze.batch.analyze_paths`, `analyze.metrics.analyze_recording`,
`analyze.report.write_report` / `Section`, `analyze.classify.ClassifyConfig`,
`analyze.stats.wilson_interval`. Nothing here imports pybullet.
"""
