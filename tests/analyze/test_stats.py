import pytest

from climb.analyze.stats import mcnemar_exact, median, paired_difference_ci, wilson_interval


@pytest.mark.parametrize("k,n,low,high", [
    (3, 3, 0.4385, 1.0),      # the paper's 3/3 per offset: still compatible with 44 %
    (0, 9, 0.0, 0.2992),
    (5, 10, 0.2366, 0.7634),
    (27, 27, 0.8754, 1.0),
])
def test_wilson_known_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=1e-4)
    assert hi == pytest.approx(high, abs=1e-4)


def test_wilson_contains_estimate_and_narrows_with_n():
    for k, n in [(1, 3), (10, 30), (100, 300)]:
        lo, hi = wilson_interval(k, n)
        assert lo < k / n < hi
    assert (wilson_interval(100, 300)[1] - wilson_interval(100, 300)[0]
            < wilson_interval(1, 3)[1] - wilson_interval(1, 3)[0])


def test_wilson_no_data_and_bad_input():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(4, 3)


def test_wilson_matches_the_textbook_values():
    lo, hi = wilson_interval(3, 3)
    assert lo == pytest.approx(0.4385, abs=1e-3) and hi == pytest.approx(1.0)
    lo, hi = wilson_interval(2, 3)
    assert (lo, hi) == pytest.approx((0.2077, 0.9385), abs=1e-3)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(4, 3)


def test_mcnemar_exact_hand_values():
    # 6 vs 16 discordant: 2 * sum_{k<=6} C(22, k) / 2^22 = 2 * 110056 / 4194304
    assert mcnemar_exact(6, 16) == pytest.approx(2 * 110056 / 2 ** 22)
    assert mcnemar_exact(16, 6) == mcnemar_exact(6, 16)
    assert mcnemar_exact(0, 5) == pytest.approx(2 / 32)          # 2 * (1/2)^5
    assert mcnemar_exact(3, 3) == 1.0 and mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(0, 1) == 1.0                            # 2 * 1/2


def test_newcombe_paired_interval_published_example():
    # Fagerland, Lydersen & Laake, Statistical Analysis of Contingency Tables (2017),
    # ch. 8, Cavo et al. (2012): [[59, 6], [16, 80]] -> -0.0621 (-0.1186 to -0.0046)
    est, lo, hi = paired_difference_ci(59, 6, 16, 80)
    assert (round(est, 4), round(lo, 4), round(hi, 4)) == (-0.0621, -0.1186, -0.0046)


def test_newcombe_paired_interval_properties():
    est, lo, hi = paired_difference_ci(10, 0, 0, 10)
    assert est == 0 and lo < 0 < hi
    est, lo, hi = paired_difference_ci(0, 20, 0, 0)              # A always, B never
    assert est == 1.0 and 0 < lo < 1 and hi == pytest.approx(1.0)
    a = paired_difference_ci(30, 12, 2, 56)
    b = paired_difference_ci(30, 2, 12, 56)
    assert a[0] == -b[0] and a[1] == pytest.approx(-b[2]) and a[2] == pytest.approx(-b[1])
    assert paired_difference_ci(0, 0, 0, 0) == (0.0, -1.0, 1.0)


def test_median():
    assert median([3.0, 1.0, 2.0]) == 2.0 and median([4.0, 1.0]) == 2.5 and median([]) is None


def test_paired_counts_tally_the_2x2_table_and_its_statistics():
    from climb.analyze.stats import PairedCounts

    c = PairedCounts.of([(True, True), (True, False), (False, True), (False, False), (True, False)])
    assert (c.both, c.only_a, c.only_b, c.neither, c.n, c.same) == (1, 2, 1, 1, 5, 2)
    assert c.difference() == paired_difference_ci(1, 2, 1, 1)
    assert c.mcnemar() == mcnemar_exact(2, 1) and c.agreement() == wilson_interval(2, 5)
    assert c.cells() == "1 / 2 / 1 / 1"


def test_one_wilson_for_integer_and_effective_sample_sizes():
    from climb.analyze.stats import Z_95, wilson_score

    assert Z_95 == 1.96
    for k, n in [(0, 3), (2, 3), (3, 3), (7, 10)]:
        assert wilson_interval(k, n) == wilson_score(k / n, n)
    lo, hi = wilson_score(0.5, 10.5)  # an effective (not integer) sample size
    assert wilson_interval(5, 10)[0] < lo < 0.5 < hi < wilson_interval(5, 10)[1]
