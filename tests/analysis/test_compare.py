"""The paired bootstrap of I% on hand-built episodes whose answers are known."""

import numpy as np
import pytest

from corridorsb3.analysis.compare import paired_intervention
from corridorsb3.analysis.metrics import compute_metrics, intervention_samples
from corridorsb3.analysis.trajectories import concatenate

from test_metrics import COR, make, straight  # pytest puts this test's own folder on sys.path


def crowded_episode():
    """Two aircraft 250 m apart all along the corridor: every traversal sample is crowded (I 100 %)."""
    return make(np.stack([straight(0.0), straight(250.0)], axis=1))


def clear_episode():
    """The same start, but the second aircraft moves 900 m off at once: no traversal sample is crowded."""
    b = straight(250.0)
    b[1:, 1] = 900.0
    return make(np.stack([straight(0.0), b], axis=1))


def test_intervention_samples_give_compute_metrics_value():
    tr = concatenate([crowded_episode(), clear_episode(), crowded_episode()])
    crowded, traversal = intervention_samples(tr)
    assert crowded.shape == traversal.shape == (3, 2)
    # x = 0, 100, ..., 900 (t = 1..10) are traversal samples; at x = 1000 the exit gate is crossed.
    assert traversal[0].tolist() == [10, 10] and crowded[0].tolist() == [10, 10]
    assert crowded[1].tolist() == [0, 0]
    has = traversal > 0
    assert compute_metrics(tr).intervention_pct == pytest.approx(100 * np.mean(crowded[has] / traversal[has]))


def test_paired_difference_and_its_interval():
    # a crowded in 5 of 10 episodes, b never: a's I% 50, b's 0, and every resample but the all-clear ones favours b.
    a = concatenate([crowded_episode() if i % 2 == 0 else clear_episode() for i in range(10)])
    b = concatenate([clear_episode() for _ in range(10)])
    r = paired_intervention(a, b, resamples=2000, seed=3)
    assert (r.a_pct, r.b_pct, r.diff_pct) == (pytest.approx(50.0), pytest.approx(0.0), pytest.approx(50.0))
    # A resample's difference is 10 points per crowded episode drawn, Binomial(10, 1/2): its 2.5 and 97.5
    # percentiles are 2 and 8 crowded episodes, its quartiles 4 and 6.
    assert (r.low_pct, r.high_pct) == (pytest.approx(20.0), pytest.approx(80.0))
    half = paired_intervention(a, b, resamples=2000, confidence=0.5, seed=3)
    assert (half.low_pct, half.high_pct) == (pytest.approx(40.0), pytest.approx(60.0))
    assert r.a_higher_share > 0.99 and r.episodes == r.sample_episodes == 10
    # Reversed, the difference changes sign; the same seed gives the same interval.
    back = paired_intervention(b, a, resamples=2000, seed=3)
    assert back.diff_pct == pytest.approx(-50.0)
    assert (back.low_pct, back.high_pct) == (pytest.approx(-r.high_pct), pytest.approx(-r.low_pct))
    assert paired_intervention(a, b, resamples=2000, seed=3) == r
    # Smaller resamples spread wider.
    small = paired_intervention(a, b, sample_episodes=2, resamples=2000, seed=3)
    assert small.low_pct < r.low_pct and small.sample_episodes == 2


def test_resamples_are_paired():
    # a and b crowded on the same episodes 0-3, a also on episode 4: a resample can only favour b if its
    # episodes were drawn apart for the two.
    a = concatenate([crowded_episode() if i <= 4 else clear_episode() for i in range(10)])
    b = concatenate([crowded_episode() if i <= 3 else clear_episode() for i in range(10)])
    r = paired_intervention(a, b, resamples=2000, seed=1)
    assert r.diff_pct == pytest.approx(10.0) and r.low_pct >= 0.0
    assert r.a_higher_share == pytest.approx(1 - 0.9 ** 10, abs=0.05)   # episode 4 drawn at least once


def test_networks_of_different_sizes_pair():
    # A batch of networks of different sizes pads its corridor rows with NaN: the same episodes still pair.
    two = np.vstack([COR, COR + [0.0, 0.0, 0.0, 0.0, 0.0]])
    padded = np.vstack([COR, np.full((1, 5), np.nan)])
    tr = concatenate([make(np.stack([straight(0.0), straight(250.0)], 1), corridors=two),
                      make(np.stack([straight(0.0), straight(900.0)], 1), corridors=padded)])
    assert np.isnan(tr.corridors).any()
    assert paired_intervention(tr, tr, resamples=50).diff_pct == 0.0


def test_identical_recordings_differ_by_nothing():
    a = concatenate([crowded_episode(), clear_episode()])
    r = paired_intervention(a, a, resamples=200)
    assert (r.diff_pct, r.low_pct, r.high_pct, r.a_higher_share) == (0.0, 0.0, 0.0, 0.0)


def test_other_episodes_are_refused():
    a = concatenate([crowded_episode(), clear_episode()])
    moved = make(np.stack([straight(0.0, x0=-200.0), straight(250.0)], axis=1))
    with pytest.raises(ValueError, match="start positions differ"):
        paired_intervention(a, concatenate([moved, clear_episode()]))
    with pytest.raises(ValueError, match="not the same episodes"):
        paired_intervention(a, crowded_episode())
    with pytest.raises(ValueError, match="sample_episodes"):
        paired_intervention(a, a, sample_episodes=0)
    other = concatenate([crowded_episode(), clear_episode()])
    other.sep_min_m = 150.0
    with pytest.raises(ValueError, match="not measured alike"):
        paired_intervention(a, other)
    shifted = concatenate([crowded_episode(), clear_episode()])
    shifted.corridors = shifted.corridors + [0.0, 10.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="corridors differ"):
        paired_intervention(a, shifted)
