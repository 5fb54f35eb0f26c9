"""tune: ``climb tune`` searches a strategy family (climb/strategies/family.py) with optuna on the
tuning file's randomized worlds, every candidate evaluated by the sweep machinery
(climb.sweep) and kept on disk (docs/tuning.md).

Modules: `climb.tune.spec` (the tuning file), `climb.tune.study` (optuna and the
evaluation), `climb.tune.report` (report.md and figures), `climb.tune.cli`.
"""
