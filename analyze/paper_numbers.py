"""The paper's own numbers, the one place every report reads them (its Fig. 9 and its
Fig. 10/11 trial). The nine offsets are `climb.config.PAPER_Y0_M` (the config holds
them: `climb paper` records that grid)."""

from __future__ import annotations

from climb.config import PAPER_Y0_M

#: The paper's two methods: without the strategy (baseline) and with it (fa, Fig. 7).
STRATEGIES = ("baseline", "fa")
#: Fig. 9: the paper's initial offsets and its trials per offset.
N_OFFSETS = len(PAPER_Y0_M)
TRIALS_PER_OFFSET = 3
#: Offsets (of 9) at which the paper's robot climbed over (Fig. 9).
OFFSETS_CLIMBED = {"baseline": 3, "fa": 9}
#: The share of trials climbed per offset, where its text says it (with the strategy:
#: at every offset; without it the text gives only the count of `OFFSETS_CLIMBED`).
PER_OFFSET_CLIMBED = {"fa": 1.0}
#: The Fig. 10/11 trial: with the strategy at y0 = -0.1425 m.
FIG11_Y0_M = -0.1425
FIG11_STRATEGY = "fa"
#: Fig. 11's time line (s, approximate): P2 enters D2 and Motion 2 starts; S < 0 and
#: Motion 3 starts.
T_D2_S = 4.5
T_S_NEGATIVE_S = 5.2

FIG9_SENTENCE = (f"Paper (Fig. 9): without the strategy the robot climbed at "
                 f"{OFFSETS_CLIMBED['baseline']} of {N_OFFSETS} offsets, with it at all "
                 f"{OFFSETS_CLIMBED['fa']}.")

__all__ = ["FIG11_STRATEGY", "FIG11_Y0_M", "FIG9_SENTENCE", "N_OFFSETS", "OFFSETS_CLIMBED",
           "PAPER_Y0_M", "PER_OFFSET_CLIMBED", "STRATEGIES", "TRIALS_PER_OFFSET", "T_D2_S",
           "T_S_NEGATIVE_S"]
