"""A flight flown in BlueSky (``corridorsb3 bluesky``): its rows, what BlueSky was set to, its loss-of-separation
count against the package's and, compared, its gap to the engine on the same episodes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from ..analysis.crosscheck import gap_rows, los_agreement
from ..analysis.evaluation import Policy, evaluate_rows
from ..analysis.trajectories import Trajectories
from ..envs.spec import EnvSpec
from ..sim.scenario import Scenario
from .bluesky import BlueSkyConfig, BlueSkyWorld

#: The metrics whose BlueSky-minus-engine gap ``bluesky --compare`` reports.
GAP_KEYS = ("conformance_pct", "success_pct", "completion_s", "delta_d_episode_median_m", "intervention_pct",
            "metering_pct", "delta_d_count", "min_separation_m")


@dataclass
class BlueSkyRun:
    """:param rows: one per fleet size, the metrics of the BlueSky flight, its settings and
        :func:`~corridorsb3.analysis.crosscheck.los_agreement` on each.
    :param trajectories: the flown trajectories, one per fleet size.
    :param flown: how BlueSky flew (type, bank, resolution, ...), for a table's title.
    :param settings: the same as data, for the JSON document.
    :param engine_rows: compared, the engine's rows on the same episodes; otherwise ``None``.
    :param gaps: compared, BlueSky minus engine per row (:data:`GAP_KEYS`); otherwise ``None``.
    """

    rows: list[dict]
    trajectories: list[Trajectories]
    flown: str
    settings: dict[str, Any]
    engine_rows: list[dict] | None = None
    gaps: list[dict] | None = None


def fly_in_bluesky(policy: Policy, scenario: str | type[Scenario], env: EnvSpec, preset: str,
                   config: BlueSkyConfig, sizes: Sequence[int], episodes: int, seed: int = 0,
                   deconfliction: str = "none", compare: bool = False,
                   on_batch: Callable[[int], None] | None = None) -> BlueSkyRun:
    """Fly ``policy`` on ``scenario`` under the settings ``env`` (a flight's: :class:`~corridorsb3.learn.flight.Flight`)
    in BlueSky, whose type defaults to that of
    aircraft ``preset``, at each of ``sizes``, ``episodes`` each from ``seed``; with ``compare``, in the engine as
    well, on the same episodes."""
    import torch as th

    th.set_num_threads(1)
    world = BlueSkyWorld(config, preset=preset)
    rows, trajectories = evaluate_rows(policy, scenario, list(sizes), episodes, seed=seed, env=env,
                                       on_batch=on_batch, deconfliction=deconfliction, world=world)
    flown = (f"BlueSky {world.actype}, bank {world.bank_deg:.1f} deg, resolution {config.resolution}"
             + (f", {config.substeps} substeps" if config.substeps > 1 else "")
             + (f", deconfliction {deconfliction}" if deconfliction != "none" else ""))
    settings = world.describe()
    for row, tr in zip(rows, trajectories):
        row.update(settings, **los_agreement(tr))
    run = BlueSkyRun(rows, trajectories, flown, settings)
    if compare:
        run.engine_rows, _ = evaluate_rows(policy, scenario, list(sizes), episodes, seed=seed, env=env,
                                           deconfliction=deconfliction)
        run.gaps = gap_rows(rows, run.engine_rows, GAP_KEYS)
    return run


def los_lines(rows: Sequence[dict]) -> list[str]:
    """Per row, the package's loss-of-separation pair-steps against BlueSky's, and where they differ."""
    out = []
    for row in rows:
        agree = row["los_only_ours"] == 0 and row["los_only_simulator"] == 0
        out.append(f"{row['agents']} aircraft: loss-of-separation pair-steps, ours {row['los_pair_steps']}, BlueSky's "
                   f"{row['simulator_los_pair_steps']}: " + ("the same pairs at the same samples" if agree else
                   f"{row['los_only_ours']} only ours, {row['los_only_simulator']} only BlueSky's"
                   + ("" if row["los_disagreement_margin_m"] is None else
                      f", within {row['los_disagreement_margin_m']:.3g} m of the separation")))
    return out


def _signed(value: float | None) -> str:
    return "n/a" if value is None else f"{value:+.3g}"


def gap_line(gaps: Sequence[dict]) -> str:
    """BlueSky minus engine, per row, on one line."""
    return "BlueSky minus engine, per row: " + "; ".join(
        f"{g['agents']} aircraft: " + ", ".join(f"{k} {_signed(g[k])}" for k in GAP_KEYS) for g in gaps)


def bluesky_tables(run: BlueSkyRun, label: str, tags: Mapping[str, Any], wide: bool = False
                   ) -> tuple[str, dict[str, Any]]:
    """What ``bluesky`` prints of ``run`` (its table, the loss-of-separation agreement and, compared, the engine's
    table and the gap), and what its JSON document holds beyond the rows.

    :param label: what flew, for the tables' titles; ``tags``: what flew where, put on the engine's rows.
    """
    from ..analysis.report import format_table

    text = [format_table(run.rows, f"{label}, flown in {run.flown}", wide=wide), "\n".join(los_lines(run.rows))]
    extra: dict[str, Any] = {"bluesky": run.settings}
    if run.engine_rows is not None:
        text.append(format_table(run.engine_rows, f"{label}, flown in corridorsb3's engine (same seeds)", wide=wide))
        text.append(gap_line(run.gaps))
        extra.update(engine_rows=[{**tags, "simulator": "corridorsb3", **r} for r in run.engine_rows],
                     gap_rows=run.gaps)
    return "\n".join(text), extra
