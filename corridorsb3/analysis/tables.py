"""One column spec for every results table: ``corridorsb3 eval``'s text table, the sweep's Markdown summary, the
comparison with the paper (``corridorsb3 benchmark``) and the deconfliction table
(the ``layers`` table of ``corridorsb3 benchmark``). A row is an ``eval --json`` row (``Metrics.to_dict()`` plus ``scenario``,
``agents`` and ``deconfliction``); each table is a tuple of column names from :data:`COLUMNS`, rendered by
:func:`text_table` or :func:`markdown_table`, so that a header and its rows always have the same columns.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ..sim.network import is_network_path

Row = Mapping[str, Any]


def scenario_label(scenario: str, width: int) -> str:
    """A scenario's name in a table: a network file by its stem (the rows keep the path), cut to ``width``."""
    text = Path(scenario).stem if is_network_path(scenario) else str(scenario)
    return text if len(text) <= width else text[:width - 1] + "~"


def _num(key: str, digits: int) -> Callable[[Row], str]:
    def render(row: Row) -> str:
        v = row.get(key)
        return "n/a" if v is None else f"{v:.{digits}f}"
    return render


def _pm(mean: str, std: str, digits: int = 0) -> Callable[[Row], str]:
    def render(row: Row) -> str:
        m, s = row.get(mean), row.get(std)
        return "n/a" if m is None or s is None else f"{m:.{digits}f} ± {s:.{digits}f}"
    return render


@dataclass(frozen=True)
class Column:
    """One column: its header, how a row renders in it, its text width, and the row key it reads (``None``
    for a composite cell), which the paper's bar and the sweep's aggregate use.

    :param header: the column's title, with its unit.
    :param render: row -> cell text.
    :param width: minimum width in the text table (right-aligned; the first columns are left-aligned).
    :param key: the metric behind the cell, if it is one number.
    :param digits: decimals of that number.
    """

    header: str
    render: Callable[[Row], str]
    width: int = 6
    key: str | None = None
    digits: int = 0


def _col(header: str, key: str, digits: int, width: int = 6) -> Column:
    return Column(header, _num(key, digits), width, key, digits)


#: Every column any table shows, by name.
COLUMNS: dict[str, Column] = {
    "scenario": Column("scenario", lambda r: scenario_label(r["scenario"], 12), 12),
    "N": Column("N", lambda r: str(r["agents"]), 3, "agents"),
    "layer": Column("layer", lambda r: str(r.get("deconfliction", "none")), 5),
    "C": _col("C%", "conformance_pct", 1),
    "S": _col("S%", "success_pct", 1),
    "T": _col("T s", "completion_s", 1),
    "S_authors": _col("S% (authors' rule)", "success_authors_pct", 1, 18),
    "T_authors": _col("T s (authors' rule)", "completion_authors_s", 1, 19),
    "free": _col("free s", "free_flight_s", 1, 6),
    "dd_median": _col("Δd ep. med m", "delta_d_episode_median_m", 0, 12),
    "dd_episode": Column("Δd ep. m±sd", _pm("delta_d_episode_mean_m", "delta_d_episode_std_m"), 12),
    "clean": _col("clean%", "clean_episodes_pct", 0),
    "dd_pooled": Column("Δd pooled m", _pm("delta_d_mean_m", "delta_d_std_m"), 11),
    "dd_count": _col("Δd count", "delta_d_count", 0, 8),
    "I": _col("I%", "intervention_pct", 1),
    "M": _col("M%", "metering_pct", 1),
    "min_sep": _col("min sep m", "min_separation_m", 0, 9),
    "los_episodes": _col("LoS ep%", "los_episodes_pct", 0, 7),
    "nmac": _col("NMAC/1k", "nmac_per_1000", 1, 7),
    "nmac_episodes": _col("NMAC ep%", "nmac_episodes_pct", 0, 8),
    "filter": _col("filter%", "filter_active_pct", 1, 7),
    # A stream's accounting (corridorsb3.analysis.traffic):
    "offered": _col("offer/h", "offered_per_h", 0, 7),
    "spawned": _col("spawned", "spawned", 0, 7),
    "arrived": _col("arrived", "arrived", 0, 7),
    "aloft": _col("aloft", "aloft_at_end", 0, 5),
    "removed": _col("removed", "removed", 0, 7),
    "queued": _col("queued", "queued_at_end", 0, 6),
    "throughput": _col("thru/h", "throughput_per_h", 1, 6),
    "delay": _col("delay s", "delay_s", 1, 7),
}

#: ``corridorsb3 eval``: Table 1's columns, then the extra ones.
EVAL_TABLE = ("scenario", "N", "C", "S", "T", "S_authors", "T_authors",
              "free", "dd_median", "dd_episode", "clean", "dd_pooled", "dd_count",
              "I", "M", "min_sep", "nmac", "nmac_episodes", "los_episodes", "filter")
#: ``corridorsb3 eval`` by default: Table 1's cells and the safety columns, within 100 characters.
EVAL_TABLE_COMPACT = ("scenario", "N", "C", "S", "T", "dd_median", "I", "M", "min_sep", "nmac", "los_episodes")
#: ``corridorsb3 eval`` of a stream: the accounting, then the metrics per aircraft that left the air and per sample.
STREAM_TABLE = ("scenario", "N", "offered", "spawned", "arrived", "aloft", "removed", "queued", "throughput", "delay",
                "S", "T", "I", "min_sep", "nmac")
STREAM_TABLE_WIDE = STREAM_TABLE[:-2] + ("C", "dd_median", "dd_pooled", "M", "min_sep", "nmac", "nmac_episodes",
                                         "los_episodes", "filter")
#: One line under a table per column, what it holds (docs/reference.md, *Metrics*, has the definitions).
COLUMN_HELP = {
    "C": "C% conformance: traversal samples inside the corridor walls",
    "S": "S% success: aircraft that reach their goal through every gate",
    "T": "T s: time of an episode's last arrival (the episode's length if one does not arrive)",
    "S_authors": "S% (authors' rule): aircraft that exit their last corridor, arrived or not (their runner)",
    "T_authors": "T s (authors' rule): when the last-indexed aircraft first comes within 350 m of its goal",
    "free": "free s: the longest route's straight-leg time at v_max",
    "dd_median": "Δd ep. med m: median over episodes of the mean shortfall below the separation in traversals",
    "dd_episode": "Δd ep. m±sd: its mean ± std over episodes",
    "clean": "clean%: episodes without such a shortfall",
    "dd_pooled": "Δd pooled m: shortfall below the separation over every close pair-step, mean ± std",
    "dd_count": "Δd count: those pair-steps",
    "I": "I% intervention: traversal samples with another aircraft closer than the separation",
    "M": "M% metering: consecutive arrivals at a goal at least the interval apart",
    "min_sep": "min sep m: the smallest distance between two flying aircraft",
    "los_episodes": "LoS ep%: episodes with a loss of separation",
    "nmac": "NMAC/1k: encounters closer than 152.4 m (500 ft) per 1,000 aircraft flown",
    "nmac_episodes": "NMAC ep%: episodes with one",
    "filter": "filter%: steps where the deconfliction layer changed an action",
}
#: What a stream's columns hold, where they differ from a fixed fleet's (docs/reference.md, *Streams*).
STREAM_HELP = {
    **COLUMN_HELP,
    "N": "N: slots (the most aircraft aloft at once)",
    "offered": "offer/h: the inflows' rates together",
    "spawned": "spawned = arrived + aloft (at the end) + removed (aloft max_flight_s)",
    "queued": "queued: requests still waiting at the end",
    "throughput": "thru/h: arrivals per hour over the episode",
    "delay": "delay s: mean over arrivals of request-to-arrival time beyond the straight-leg time at v_max",
    "S": "S%: of the aircraft that left the air, those that arrived through every gate",
    "T": "T s: mean time aloft of an arrival",
    "C": "C%, I%: per aircraft that left the air",
}
#: The sweep's summary: mean ± std over training seeds of each number.
SWEEP_TABLE = ("C", "S", "T", "dd_median", "I", "M")
#: What a tactical layer changes (``corridorsb3 benchmark``'s ``layers`` table).
DECONFLICTION_TABLE = ("N", "layer", "dd_count", "los_episodes", "min_sep", "C", "S", "T", "I", "filter")


def columns(names: Sequence[str]) -> list[Column]:
    """The :class:`Column` of each name; an unknown name is a ``KeyError`` naming it."""
    return [COLUMNS[n] for n in names]


def text_table(rows: Sequence[Row], names: Sequence[str], left: int = 1) -> str:
    """A fixed-width table: a header line, then one line per row; the first ``left`` columns left-aligned."""
    cols = columns(names)

    def line(cells: Sequence[str]) -> str:
        return " ".join(f"{c:<{col.width}}" if k < left else f"{c:>{col.width}}"
                        for k, (c, col) in enumerate(zip(cells, cols)))

    return "\n".join([line([c.header for c in cols])] + [line([c.render(r) for c in cols]) for r in rows])


def markdown_table(rows: Sequence[Sequence[str]], headers: Sequence[str]) -> str:
    """A Markdown table of already rendered cells; every row must have one cell per header."""
    for r in rows:
        if len(r) != len(headers):
            raise ValueError(f"a row of {len(r)} cells under {len(headers)} headers")
    out = ["| " + " | ".join(headers) + " |", "| " + " | ".join("---" for _ in headers) + " |"]
    return "\n".join(out + ["| " + " | ".join(r) + " |" for r in rows])
