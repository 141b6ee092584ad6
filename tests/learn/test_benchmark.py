"""corridorsb3 benchmark: a spec validated once, one tidy table, the paper's tables computed from its rows."""

import csv
import json
from pathlib import Path

import pytest
import yaml

from corridorsb3.analysis.evaluation import World
from corridorsb3.analysis.paper import cells_met, table1
from corridorsb3.learn.benchmark import BenchmarkSpec
from conftest import one_line_exit_2, run_cli_here as cli

ROOT = Path(__file__).resolve().parents[2]
SPEC = {"name": "tiny", "policies": {"learned": {"model": str(ROOT / "models" / "{scenario}.zip")},
                                     "sequencer": {"controller": "sequencer"}},
        "scenarios": ["single", "consecutive"], "agents": [3, 5], "seeds": [0, 1], "episodes": 2,
        "settings": ["paper"],
        "tables": ["paper", "intervals", "rows"], "paired": ["learned", "sequencer"]}


def test_a_benchmark_writes_one_row_per_cell_and_counts_the_paper_cells_from_them(tmp_path):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(SPEC))
    r = cli("benchmark", "s.yaml", "--out", "out", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "out" / "rows.json").read_text())
    rows = doc["rows"]
    assert doc["command"] == "corridorsb3 benchmark s.yaml --out out"
    assert sorted((x["policy"], x["scenario"], x["seed"], x["agents"]) for x in rows) == sorted(
        (p, c, s, n) for p in ("learned", "sequencer") for c in ("single", "consecutive") for s in (0, 1)
        for n in (3, 5))
    assert all(x["setting"] == "paper" and x["episodes"] == 2 for x in rows)
    with open(tmp_path / "out" / "rows.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows) and table[0]["policy"] == rows[0]["policy"]
    md = (tmp_path / "out" / "tables.md").read_text()
    paper = table1()
    for label in ("learned", "sequencer"):
        for seed in (0, 1):
            of = [x for x in rows if x["policy"] == label and x["seed"] == seed]
            each = {c: sum(sum(cells_met(x, paper[(c, x["agents"])]).values()) for x in of if x["scenario"] == c)
                    for c in ("single", "consecutive")}
            theirs = sum(sum(cells_met(x, paper[(x["scenario"], x["agents"])], "authors").values()) for x in of)
            assert (f"seed {seed}: {sum(each.values())} of 20 (single {each['single']}, consecutive "
                    f"{each['consecutive']}), {theirs} by the authors' S and T") in md
    assert md.count("| learned | paper | none | single |") == 2 + 4    # intervals (2 sizes) and rows (4)
    assert len(doc["paired"]) == 8 and "paired bootstrap" in md


@pytest.mark.parametrize("change, words", [
    ({"policies": {"x": {"controller": "nope"}}}, "controller must be one of"),
    ({"policies": {"x": {"model": "a.zip", "controller": "scripted"}}}, "exactly one of"),
    ({"agents": [0]}, "agents must be fleet sizes"),
    ({"settings": ["moon"]}, "settings must be among"),
    ({"tables": ["pie"]}, "tables must be among"),
    ({"paired": ["learned", "nobody"]}, "paired must name two"),
    ({"colour": 1}, "unknown key colour"),
    ({"seeds": [0, 0]}, "seeds must not repeat"),
    ({"policies": {"x": {"model": "models/{name}.zip"}}}, "model may use only {scenario}"),
    ({"policies": {"x": {"controller": "sequencer", "fields": {"colour_m": 1}}}}, "sequencer has no field colour_m"),
    ({"policies": {"x": {"controller": "sequencer", "fields": {"config": 1}}}}, "has no field config"),
    ({"policies": {"x": {"controller": "sequencer", "fields": {"margin_m": "wide"}}}}, "must be a number"),
    ({"policies": {"x": {"model": "a.zip", "fields": {"margin_m": 1}}}}, "only a controller has them"),
    ({"worlds": ["moon"]}, "worlds must be among"),
    ({"tables": ["gaps"]}, "gaps table needs"),
    ({"worlds": ["bluesky", "engine"], "tables": ["gaps"]}, "gaps table needs"),
    ({"detail": ["nobody"]}, "detail must name"),
    ({"worlds": ["bluesky-mvp"], "deconfliction": ["mvp"]}, "flies no package layer"),
])
def test_a_bad_spec_is_one_line_before_anything_flies(tmp_path, change, words):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({**SPEC, **change}))
    line = one_line_exit_2(cli("benchmark", "s.yaml", "--out", "out", cwd=tmp_path))
    assert words in line and "s.yaml" in line
    assert not (tmp_path / "out").exists()


def test_a_missing_zip_is_refused_before_anything_flies(tmp_path):
    spec = {**SPEC, "policies": {"learned": {"model": "nowhere/{scenario}.zip"}}, "paired": None}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({k: v for k, v in spec.items() if v is not None}))
    assert "nowhere/single.zip" in one_line_exit_2(cli("benchmark", "s.yaml", "--out", "out", cwd=tmp_path))


def test_every_spec_in_the_repo_validates():
    specs = sorted((ROOT / "benchmarks" / "specs").glob("*.yaml"))
    assert specs
    for path in specs:
        BenchmarkSpec.read(path).check()


def test_a_spec_section_of_a_document_is_replaced_in_place_or_appended():
    from corridorsb3.learn.benchmark import replace_section, section_markers

    start, end = section_markers("A")
    doc = f"# Results\n\nintro\n\n{start}\nold A\n{end}\n\nafter\n"
    once = replace_section(doc, "A", "new A\n")
    assert once == f"# Results\n\nintro\n\n{start}\nnew A\n{end}\n\nafter\n"
    assert replace_section(once, "A", "new A\n") == once
    both = replace_section(once, "B", "b")
    assert both.startswith(once.rstrip()) and both.endswith(f"{section_markers('B')[0]}\nb\n{section_markers('B')[1]}\n")


def test_doc_sections_with_broken_markers_are_refused_before_anything_flies(tmp_path):
    from corridorsb3.learn.benchmark import section_markers

    (tmp_path / "s.yaml").write_text(yaml.safe_dump({**SPEC, "scenarios": ["single"], "agents": [3], "seeds": [0],
                                                     "episodes": 1}))
    start, end = section_markers("tiny")
    (tmp_path / "doc.md").write_text(f"# doc\n\nkeep me\n\n{start}\nold\n")   # an end marker lost by hand
    line = one_line_exit_2(cli("benchmark", "s.yaml", "--out", "out", "--doc", "doc.md", cwd=tmp_path))
    assert "markers" in line and not (tmp_path / "out").exists()
    (tmp_path / "doc.md").write_text(f"# doc\n\nkeep me\n\n{start}\nold\n{end}\n\nafter\n")
    r = cli("benchmark", "s.yaml", "--out", "out", "--doc", "doc.md", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "doc.md").read_text()
    assert "keep me" in text and text.endswith("after\n") and "old" not in text and "## tiny" in text


def _spec(**change) -> BenchmarkSpec:
    return BenchmarkSpec.from_dict({**SPEC, "paired": None, **change} if "paired" in change else
                                   {k: v for k, v in {**SPEC, **change}.items() if k != "paired"}, ROOT)


def test_a_controllers_fields_are_what_flies():
    from corridorsb3.analysis.evaluation import evaluate_rows
    from corridorsb3.control.sequencer import SequencerController
    from corridorsb3.envs.env import make_env
    from corridorsb3.envs.spec import EnvSpec
    from corridorsb3.learn.benchmark import run_benchmark

    spec = _spec(policies={"sequencer": {"controller": "sequencer"},
                           "clear": {"controller": "sequencer", "fields": {"lane_clearance_m": 340}}},
                 scenarios=["single"], agents=[3], seeds=[11], episodes=6)
    rows, _ = run_benchmark(spec, log=lambda m: None)
    got = {r["policy"]: r for r in rows}
    env = make_env("single", setting="paper")
    want, _ = evaluate_rows(SequencerController(env.config, env.obs_layout, lane_clearance_m=340), "single", [3], 6,
                            seed=11, env=EnvSpec(overrides={"setting": "paper"}))
    assert got["clear"]["intervention_pct"] == pytest.approx(want[0]["intervention_pct"], abs=1e-9)
    assert got["clear"]["intervention_pct"] != pytest.approx(got["sequencer"]["intervention_pct"], abs=1e-6)


class _Halved(World):
    """A world that flies half of every action and counts no loss of separation: its rows differ from the
    engine's, and its count disagrees wherever the package's finds a pair."""

    def describe(self):
        return {"simulator": "halved"}

    def begin(self, fleet, rows):
        self.n, self.episodes = fleet.n_agents, rows // fleet.n_agents

    def step(self, fleet, u, envs):
        fleet.step(0.5 * u, envs)

    def end(self, samples):
        import numpy as np

        return {"simulator_los": np.zeros((self.episodes, samples, self.n, self.n), dtype=bool)}


def test_another_world_is_flown_beside_the_engine_and_differenced_against_it():
    from corridorsb3.analysis.benchmark_tables import gaps_table
    from corridorsb3.learn.benchmark import run_benchmark

    spec = _spec(policies={"sequencer": {"controller": "sequencer"}}, scenarios=["single"], agents=[5], seeds=[0],
                 episodes=3, worlds=["engine", "bluesky"], tables=["gaps"])
    with pytest.raises(ValueError, match="does not supply"):
        run_benchmark(spec, log=lambda m: None)
    worlds = []
    rows, _ = run_benchmark(spec, log=lambda m: None, worlds={"bluesky": lambda preset: worlds.append(preset)
                                                               or _Halved()})
    assert worlds == ["paper"] and [r["world"] for r in rows] == ["engine", "bluesky"]
    assert rows[1]["simulator"] == "halved" and "simulator" not in rows[0]   # what flew, on its rows
    engine, other = rows
    assert other["completion_s"] != pytest.approx(engine["completion_s"])
    assert other["simulator_los_pair_steps"] == 0 and other["los_only_ours"] == other["los_pair_steps"]
    line = next(x for x in gaps_table(rows).splitlines() if x.startswith("| sequencer"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[5] == "bluesky" and float(cells[9]) == pytest.approx(other["completion_s"] - engine["completion_s"],
                                                                       abs=0.051)
    assert cells[11] == f"{other['los_pair_steps']} vs 0"


def test_tables_only_rebuilds_the_tables_from_the_rows_flown(tmp_path):
    spec = {**SPEC, "scenarios": ["single"], "agents": [3], "seeds": [0], "episodes": 2}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(spec))
    assert cli("benchmark", "s.yaml", "--out", "out", cwd=tmp_path).returncode == 0
    first = (tmp_path / "out" / "tables.md").read_text()
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({**spec, "tables": ["rows"], "detail": ["learned"]}))
    r = cli("benchmark", "s.yaml", "--out", "out", "--tables-only", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    again = (tmp_path / "out" / "tables.md").read_text()
    assert again.splitlines()[2] == first.splitlines()[2]   # the command and date that flew the rows
    assert "| learned | paper | none | single | 3 | 0 |" in again and "paired bootstrap" in again
    assert "seed 0:" not in again   # no paper table asked for now
    # detail limits the per-cell tables to the policies it names; every policy keeps its count line.
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({**spec, "tables": ["paper"], "detail": ["sequencer"]}))
    assert cli("benchmark", "s.yaml", "--out", "out", "--tables-only", cwd=tmp_path).returncode == 0
    detail = (tmp_path / "out" / "tables.md").read_text()
    assert detail.count("each cell `value") == 1 and "**learned**" in detail and "**sequencer**" in detail
    assert detail.index("**learned**") < detail.index("**sequencer**") < detail.index("each cell `value")
    (tmp_path / "t.yaml").write_text(yaml.safe_dump({**spec, "name": "other"}))
    assert "not of 'other'" in one_line_exit_2(cli("benchmark", "t.yaml", "--out", "out", "--tables-only",
                                                   cwd=tmp_path))
    assert "--tables-only flies nothing" in one_line_exit_2(
        cli("benchmark", "s.yaml", "--out", "out", "--tables-only", "--episodes", "3", cwd=tmp_path))


def test_bluesky_s_own_resolution_is_never_stacked_on_a_layer():
    from corridorsb3.learn.benchmark import run_benchmark

    spec = _spec(policies={"sequencer": {"controller": "sequencer"}}, scenarios=["single"], agents=[3], seeds=[0],
                 episodes=2, deconfliction=["none", "mvp"], worlds=["engine", "bluesky-mvp"], tables=["layers"])
    said = []
    rows, _ = run_benchmark(spec, log=said.append, worlds={"bluesky-mvp": lambda preset: _Halved()})
    assert [(r["world"], r["deconfliction"]) for r in rows] == [("engine", "none"), ("bluesky-mvp", "none"),
                                                                ("engine", "mvp")]
    assert any("two resolvers would stack" in m for m in said)


def test_the_tidy_csv_has_every_rows_columns():
    import csv as _csv
    import io

    from corridorsb3.analysis.benchmark_tables import tidy_csv

    rows = [{"policy": "a", "world": "engine", "success_pct": 1.0},
            {"policy": "a", "world": "bluesky", "success_pct": 2.0, "simulator": "bluesky", "los_pair_steps": 3}]
    table = list(_csv.DictReader(io.StringIO(tidy_csv(rows))))
    assert table[1]["simulator"] == "bluesky" and table[1]["los_pair_steps"] == "3" and table[0]["simulator"] == ""


def test_a_scenario_pattern_may_be_absolute_or_relative_to_the_spec():
    held = ROOT / "scenarios" / "networks" / "held-out" / "city"
    rel = _spec(scenarios=["scenarios/networks/held-out/city/*.yaml"], agents=[3], seeds=[0])
    ab = _spec(scenarios=[str(held / "*.yaml")], agents=[3], seeds=[0])
    assert rel.scenarios == ab.scenarios and len(rel.scenarios) == len(list(held.glob("*.yaml"))) >= 4
    with pytest.raises(ValueError, match="no file matches"):
        _spec(scenarios=[str(held / "nothing-*.yaml")], agents=[3], seeds=[0])
