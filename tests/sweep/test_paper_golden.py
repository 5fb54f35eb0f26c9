"""Golden tests of the paper's grid (`climb paper`): what a refactor must not change.

The file stems (strategy, offset, seed, trial id) of the 54 trials come from the configs
alone, so a change to them means a change to the config or to its canonical form. They are
listed as named before the engine entered file names (issue 33), `legacy_file_stem`: the
trial ids are the same, and today's names add the engine after the strategy. The
outcomes of a few real trials (slow) are `climb analyze`'s of the default engine
(pybullet). A deliberate change to the physics or the config updates these lists, and
docs/results.md says what it changed.
"""

from __future__ import annotations

import pytest

from climb.sweep.experiment import paper_experiment

PAPER_GRID_STEMS = (
    "baseline_y+0.0000_s0_37b876398680", "baseline_y+0.0000_s1_6f412c4771b7", "baseline_y+0.0000_s2_025a097dceeb",
    "baseline_y-0.0025_s0_c3b4c76098ee", "baseline_y-0.0025_s1_2cf32686da57", "baseline_y-0.0025_s2_9ecca085e9dd",
    "baseline_y-0.0225_s0_5d979c13718a", "baseline_y-0.0225_s1_3657e5f5ee86", "baseline_y-0.0225_s2_142a8ccd24a5",
    "baseline_y-0.0425_s0_92227afe5a70", "baseline_y-0.0425_s1_0f78bf6cc6cf", "baseline_y-0.0425_s2_fdd6c9b34749",
    "baseline_y-0.0625_s0_affc603062b5", "baseline_y-0.0625_s1_8d7c57c15eee", "baseline_y-0.0625_s2_28c9f64de0e8",
    "baseline_y-0.0825_s0_853725170d1c", "baseline_y-0.0825_s1_91d679de1487", "baseline_y-0.0825_s2_6930d1b4cf10",
    "baseline_y-0.1025_s0_ee842b32c332", "baseline_y-0.1025_s1_da3f0043be9b", "baseline_y-0.1025_s2_46051ca9e84b",
    "baseline_y-0.1225_s0_a4a51834cbc6", "baseline_y-0.1225_s1_3c5fec61c2b7", "baseline_y-0.1225_s2_cfc2f2729ef7",
    "baseline_y-0.1425_s0_08f899ab2311", "baseline_y-0.1425_s1_47208b2aff7b", "baseline_y-0.1425_s2_0f85c6e1a7ea",
    "fa_y+0.0000_s0_7001c056d11d", "fa_y+0.0000_s1_e8f53b345358", "fa_y+0.0000_s2_9bae9a892b81",
    "fa_y-0.0025_s0_c00da15ab34b", "fa_y-0.0025_s1_2e443adb07ab", "fa_y-0.0025_s2_c4e5acc8dcff",
    "fa_y-0.0225_s0_974f34a80557", "fa_y-0.0225_s1_5f3647699be1", "fa_y-0.0225_s2_ac0353932a98",
    "fa_y-0.0425_s0_c848de6f36d3", "fa_y-0.0425_s1_a951fdedc1b2", "fa_y-0.0425_s2_2d7af10f6ddc",
    "fa_y-0.0625_s0_95d224975ac1", "fa_y-0.0625_s1_bbcc59b86232", "fa_y-0.0625_s2_bc081aae12d1",
    "fa_y-0.0825_s0_8f391938a353", "fa_y-0.0825_s1_a0dd13b73064", "fa_y-0.0825_s2_4db9ac4fb526",
    "fa_y-0.1025_s0_4c08991a6973", "fa_y-0.1025_s1_ca7515a66ad5", "fa_y-0.1025_s2_e5b78f9da037",
    "fa_y-0.1225_s0_0d5f969812ef", "fa_y-0.1225_s1_332b585dd22e", "fa_y-0.1225_s2_b5f0daac21c6",
    "fa_y-0.1425_s0_859e204747c1", "fa_y-0.1425_s1_c3cb9fd32d1f", "fa_y-0.1425_s2_7b03764be99f",
)

#: A few short real trials of the grid and their outcome (outcome, failure mode), pybullet.
#: They change only with a deliberate change of the physics: the same at a0cb912 and after
#: issue 16's belt contacts (de3458e); fa at y0 = -0.1425, seed 0, went from climbed to slid
#: when pybullet's contacts became as compliant as MuJoCo's (contact_stiffness_n_m = 3e5).
GOLDEN_OUTCOMES = {
    "baseline_y-0.1425_s0_08f899ab2311": ("climbed", None),
    "baseline_y-0.0025_s1_2cf32686da57": ("carried_back", None),
    "fa_y-0.1425_s0_859e204747c1": ("slid", "riding_sphere"),
    "fa_y-0.1425_s2_7b03764be99f": ("slid", "riding_sphere"),
}


def test_the_paper_grid_has_its_trial_ids():
    configs = paper_experiment().configs
    stems = sorted(c.legacy_file_stem for c in configs)
    assert len(stems) == 54
    assert stems == sorted(PAPER_GRID_STEMS)
    for c in configs:  # today's names: the same, with the engine after the strategy
        strategy, rest = c.legacy_file_stem.split("_y", 1)
        assert c.file_stem == f"{strategy}_pybullet_y{rest}"


@pytest.mark.slow
def test_a_few_real_paper_trials_keep_their_outcomes(tmp_path):
    from climb.analyze.metrics import analyze_file
    from climb.record.runner import run_trial

    configs = {c.legacy_file_stem: c for c in paper_experiment().configs}
    got = {}
    for stem in GOLDEN_OUTCOMES:
        row = analyze_file(run_trial(configs[stem], tmp_path).path)
        assert row["status"] == "ok", row["error"]
        got[stem] = (row["outcome"], row["failure_mode"])
    assert got == GOLDEN_OUTCOMES
