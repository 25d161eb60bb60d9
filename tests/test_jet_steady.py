"""Loss rates (Eqs 5-12/5-13) and the 15 % steady-state criterion (Eq 5-14) on constructed sequences."""
import numpy as np
import pytest

from labreduce.kinds.jet.steady import (air_jet_index_5h, loss_rates, percent_loss_per_hour,
                                        relative_difference_percent, steady_state_window, window_rate)


def test_relative_difference_is_eq_5_14():
    assert relative_difference_percent(1.0, 1.1) == pytest.approx(0.1 / 1.05 * 100, rel=1e-12)
    assert relative_difference_percent(2.0, 1.0) == pytest.approx(100 / 1.5, rel=1e-12)


DECAY = [10.0, 5.0, 3.0, 2.9, 3.0, 2.95]  # e: 66.7, 50, 3.4, 3.4, 1.7


def test_two_consecutive_values_below_threshold():
    w = steady_state_window(DECAY, 15, 2)
    assert w.steady and w.start == 4  # reached at the rate that completes the run of two e < 15 %
    assert steady_state_window(DECAY, 15, 2, from_run_start=True).start == 2  # the whole run
    assert steady_state_window(DECAY, 15, 1).start == 3
    assert np.isnan(w.e_percent[0]) and w.e_percent[2] == pytest.approx(2 / 4 * 100, rel=1e-12)


def test_threshold_and_count_are_options():
    r = [1.0, 1.2, 1.0, 1.2, 1.0, 1.2]  # every e = 18.2 %
    assert not steady_state_window(r, 15, 2).steady
    assert steady_state_window(r, 20, 2).steady
    assert not steady_state_window([1.0, 1.01, 1.02, 1.6, 1.0, 1.4], 15, 3).steady
    assert steady_state_window([1.0, 1.01, 1.02, 1.03, 1.6], 15, 3).start == 3


def test_never_steady_and_too_short_are_reported_as_such():
    w = steady_state_window([1.0, 2.0, 1.0, 2.0, 1.0], 15, 2)
    assert not w.steady and w.start is None and "no 2 consecutive" in w.reason
    w = steady_state_window([3.0, 3.0], 15, 2)
    assert not w.steady and "too short" in w.reason


def test_drift_check_moves_the_window_past_a_slow_decline():
    r = 100 * (1 - 0.03 * np.arange(12))  # e ≈ 3-4 %: the neighbour criterion passes at once
    t = np.arange(12) * 43200.0
    plain = steady_state_window(r, 15, 2)
    checked = steady_state_window(r, 15, 2, t_s=t, drift_limit_percent=15)
    assert plain.start == 2
    assert checked.steady and checked.start > plain.start
    rest = r[checked.start:]
    assert (rest[0] - rest[-1]) / rest.mean() <= 0.15 + 1e-12


def test_loss_rates_bed_mass_bases_and_filter_replacement():
    day = 86400.0
    t = np.array([0, 0.5, 1.0, 1.0 + 600 / day, 1.5]) * day
    m = np.array([400.0, 401.0, 402.5, 390.0, 391.2]) * 1e-3  # row 3: new filter, tare 390 g
    rep = [False, False, False, True, False]
    iv = loss_rates(t, m, rep, 3.2, "measurement")
    assert list(iv["measured"]) == [True, True, False, True]
    assert np.isnan(iv["rate_per_s"].iloc[2])
    # cumulative loss carries over the replacement: 1.0 + 1.5 + 1.2 g
    assert iv["cum_loss_kg"].iloc[-1] == pytest.approx(3.7e-3, rel=1e-12)
    assert iv["bed_mass_kg"].iloc[-1] == pytest.approx(3.2 - 3.7e-3, rel=1e-12)
    dt = 0.5 * day
    assert iv["rate_per_s"].iloc[0] == pytest.approx(1.0e-3 / ((3.2 - 1.0e-3) * dt), rel=1e-12)
    start = loss_rates(t, m, rep, 3.2, "interval_start")
    assert start["rate_per_s"].iloc[1] == pytest.approx(1.5e-3 / ((3.2 - 1.0e-3) * dt), rel=1e-12)
    init = loss_rates(t, m, rep, 3.2, "initial")
    assert init["rate_per_s"].iloc[3] == pytest.approx(1.2e-3 / (3.2 * (0.5 * day - 600)), rel=1e-12)
    with pytest.raises(ValueError):
        loss_rates(t, m, rep, 3.2, "end")


def test_window_rate_is_time_weighted_and_indices():
    dm = np.array([1.0, 2.0, 1.5]) * 1e-3
    mb = np.array([3.2, 3.198, 3.1965])
    dt = np.array([10, 14, 10]) * 3600.0
    v, se, n = window_rate(dm, mb, dt)
    assert v == pytest.approx(dm.sum() / (mb * dt).sum(), rel=1e-12) and n == 3
    r = dm / (mb * dt)
    assert se == pytest.approx(np.std(r, ddof=1) / np.sqrt(3), rel=1e-12)
    assert window_rate(dm, mb, dt, "last")[0] == pytest.approx(r[-1], rel=1e-12)
    assert percent_loss_per_hour(2.9e-9) == pytest.approx(2.9e-9 * 3.6e5, rel=1e-12)
    assert air_jet_index_5h(2.9e-9) == pytest.approx(100 * 2.9e-9 * 18000, rel=1e-4)  # small-rate limit
