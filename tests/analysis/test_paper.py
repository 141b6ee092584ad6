"""The paper's bar and the model-selection rule (corridorsb3.analysis.paper)."""

import pytest

from corridorsb3.analysis.paper import cells_met, selection_key, table1

_MEETS_SINGLE_3 = {"conformance_pct": 99.5, "success_pct": 100.0, "completion_s": 60.0,
                   "delta_d_episode_median_m": 0.0, "intervention_pct": 0.5}


def test_table1_is_the_papers_nine_rows():
    t = table1()
    assert sorted(t) == [(s, n) for s in ("consecutive", "single", "split") for n in (3, 5, 10)]
    assert t[("single", 3)]["T"] == 60.5 and t[("consecutive", 10)]["S"] == 83 and t[("split", 10)]["I"] == 12
    t[("single", 3)]["T"] = 0.0  # a copy: the next caller still gets the paper's
    assert table1()[("single", 3)]["T"] == 60.5


def test_cells_met_reads_each_column_in_its_direction():
    paper = table1()[("single", 3)]
    assert all(cells_met(_MEETS_SINGLE_3, paper).values())
    slow = dict(_MEETS_SINGLE_3, completion_s=60.6, success_pct=98.9, intervention_pct=None)
    assert cells_met(slow, paper) == {"C": True, "S": False, "T": False, "dd_mean": True, "I": False}


def test_selection_key_counts_cells_first_then_the_tie_break():
    fast = {3: _MEETS_SINGLE_3}
    slow = {3: dict(_MEETS_SINGLE_3, completion_s=70.0, success_pct=100.0, intervention_pct=0.0)}
    assert selection_key("single", fast) == (5, pytest.approx(99.5 + 100.0 - 0.5, abs=1e-9))
    assert selection_key("single", slow)[0] == 4
    # More S + C - I does not outweigh a cell: a model that is slower but cleaner loses.
    assert selection_key("single", slow)[1] > selection_key("single", fast)[1]
    assert selection_key("single", fast) > selection_key("single", slow)
    both = selection_key("single", {3: _MEETS_SINGLE_3, 10: _MEETS_SINGLE_3})
    assert both[0] == 5 + 5 and both[1] == pytest.approx(2 * 199.0, abs=1e-9)


def test_selection_key_refuses_a_size_the_paper_lacks():
    with pytest.raises(ValueError, match="no row for 'single' at 4 aircraft"):
        selection_key("single", {4: _MEETS_SINGLE_3})
