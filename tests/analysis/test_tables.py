"""One column spec for every results table: headers and rows always have the same columns."""

import pytest

from corridorsb3 import make_env
from corridorsb3.analysis.evaluation import evaluate_rows
from corridorsb3.analysis.tables import (COLUMN_HELP, COLUMNS, DECONFLICTION_TABLE, EVAL_TABLE, EVAL_TABLE_COMPACT,
                                         SWEEP_TABLE, columns, markdown_table, text_table)
from corridorsb3.cli import main
from corridorsb3.control.scripted import ScriptedController


@pytest.fixture(scope="module")
def rows():
    probe = make_env("split")
    out, _ = evaluate_rows(ScriptedController(probe.config, probe.obs_layout), "split", [3, 10], 3, seed=1,
                           deconfliction="cbf")
    return out


def _cells(line: str, names) -> list[str]:
    """Cut a text-table line at the spec's column widths (one space between columns)."""
    out, at = [], 0
    for col in columns(names):
        out.append(line[at:at + col.width])
        at += col.width + 1
    assert at - 1 == len(line), f"line of {len(line)} characters, the columns take {at - 1}: {line!r}"
    return out


@pytest.mark.parametrize("names", [EVAL_TABLE, EVAL_TABLE_COMPACT, SWEEP_TABLE, DECONFLICTION_TABLE])
def test_every_row_fills_exactly_the_header_columns(rows, names):
    header, *body = text_table(rows, names).splitlines()
    assert [c.strip() for c in _cells(header, names)] == [COLUMNS[n].header for n in names]
    assert len(body) == len(rows)
    for line in body:
        assert all(c.strip() for c in _cells(line, names))


@pytest.mark.parametrize("wide", [False, True])
def test_the_cli_prints_the_spec(rows, capsys, tmp_path, wide):
    names = EVAL_TABLE if wide else EVAL_TABLE_COMPACT
    assert main(["eval", "--policy", "scripted", "--scenario", "split", "--agents", "3", "10", "--episodes", "3",
                 "--seed", "1", "--deconfliction", "cbf", "--no-progress"] + (["--wide"] if wide else [])) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("policy: scripted, setting paper")
    table = text_table(rows, names).splitlines()
    assert lines[1:1 + len(table)] == table
    for line in lines[2:1 + len(table)]:
        _cells(line, names)
    # Then what each column holds, every one of them, in lines that fit 100 columns, as the table does.
    legend = " ".join(lines[1 + len(table):])
    assert all(COLUMN_HELP[n].split(":")[0] in legend for n in names if n in COLUMN_HELP)
    assert all(len(line) <= 100 for line in lines[1:]) != wide   # the wide table does not fit


def test_markdown_rows_must_match_the_headers():
    assert markdown_table([["a", "b"]], ["x", "y"]).splitlines() == ["| x | y |", "| --- | --- |", "| a | b |"]
    with pytest.raises(ValueError, match="3 cells under 2 headers"):
        markdown_table([["a", "b", "c"]], ["x", "y"])


def test_missing_metrics_render_as_n_a():
    row = {"scenario": "single", "agents": 3, "conformance_pct": None, "delta_d_mean_m": None,
           "delta_d_std_m": None}
    assert COLUMNS["C"].render(row) == "n/a" and COLUMNS["dd_pooled"].render(row) == "n/a"
