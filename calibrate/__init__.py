"""``climb calibrate``: fit the model's unknowns to recordings (docs/calibration.md).

    space     the space file: [base], [space] (the fitted fields), [objective]
    data      DATA: climb recordings, folders, ROS 2 bags -> `Recording` (poses, start, commands)
    residual  the trajectories' residual and its RMS (pure)
    simulate  a candidate x a recording -> a replay trial; a batch through the sweep's backends
    study     the optuna search (SQLite study, resume, progress, batches)
    lsq       the least-squares search (mujoco.minimize)
    intervals bootstrap / Gauss-Newton intervals, profiles, identifiability (pure)
    outcomes  --target-outcomes: an outcome table as the target
    fit       the trajectory objective, result.json, calibrated.toml
    report    report.md / report.html
    cli       the command

Above record/, analyze/, sweep/ and tune/: it imports them, none of them imports it.
"""
