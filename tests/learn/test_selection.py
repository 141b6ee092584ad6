"""corridorsb3 select: the validation rule, ties, bad input."""

from pathlib import Path

from corridorsb3.analysis.evaluation import VALIDATION_STREAM, SB3Policy, run_episodes
from corridorsb3.analysis.metrics import compute_metrics
from corridorsb3.analysis.paper import selection_key
from corridorsb3.learn.modelio import load_policy, model_env
from conftest import one_line_exit_2, run_cli_here as cli

ROOT = Path(__file__).resolve().parents[2]
SINGLE, SPLIT = str(ROOT / "models" / "single.zip"), str(ROOT / "models" / "split.zip")


def _key(path: str, scenario: str, episodes: int):
    policy, card = load_policy(path)
    rows = {n: compute_metrics(run_episodes(SB3Policy(policy), scenario, n, episodes, seed=0,
                                            env=model_env(card, scenario),
                                            stream=VALIDATION_STREAM)).to_dict() for n in (3, 5, 10)}
    return selection_key(scenario, rows)


def test_select_picks_the_most_cells_on_validation_episodes_and_a_tie_keeps_the_first(tmp_path):
    r = cli("select", "--scenario", "single", SPLIT, SINGLE, "--episodes", "4", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    keys = {p: _key(p, "single", 4) for p in (SPLIT, SINGLE)}
    assert keys[SPLIT] != keys[SINGLE]
    want = max((SPLIT, SINGLE), key=lambda p: keys[p])
    assert r.stdout.strip().splitlines()[-1] == f"selected {want}"
    assert f"{SINGLE}: {keys[SINGLE][0]}/15 cells" in r.stdout
    import shutil

    shutil.copyfile(SINGLE, tmp_path / "a.zip")   # the same policy twice: the one listed first stays
    r = cli("select", "--scenario", "single", "a.zip", SINGLE, "--episodes", "2", cwd=tmp_path)
    assert r.stdout.strip().splitlines()[-1] == "selected a.zip"
    r = cli("select", "--scenario", "single", SINGLE, "a.zip", "--episodes", "2", cwd=tmp_path)
    assert r.stdout.strip().splitlines()[-1] == f"selected {SINGLE}"


def test_select_refuses_an_unreadable_zip_before_evaluating_anything(tmp_path):
    (tmp_path / "bad.zip").write_text("not a zip")
    line = one_line_exit_2(cli("select", "--scenario", "single", SINGLE, "bad.zip", cwd=tmp_path))
    assert "bad.zip" in line
    one_line_exit_2(cli("select", "--scenario", "nowhere", SINGLE, cwd=tmp_path))
    assert "selects among generalists" in one_line_exit_2(cli("select", "--scenario", "random", SINGLE,
                                                              cwd=tmp_path))
