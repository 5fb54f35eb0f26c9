import pytest

from climb.analyze.stats import wilson_interval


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
