"""Case rows, case summaries and the episodes CSV."""

import csv
import math

import pytest

from dronerace.env.terminations import Termination
from dronerace.evaluate.report import format_summary_table
from dronerace.evaluate.summary import EPISODE_COLUMNS, episode_rows, summarize_case, summarize_pool, write_episodes_csv

F, C, T = Termination.FINISH, Termination.COLLISION, Termination.TIMEOUT
CASE = {"suite": "levels", "case": "level-1", "level": 1, "track": None, "obstacles": True, "mirror": False,
        "seed": 7}


def _rows(make_table, make_metrics):
    table = make_table([F, C, F, T], steps=[50, 10, 60, 100])
    return episode_rows(CASE, table, make_metrics(4), step_dt=0.04)


def test_rows_lap_time_only_for_finished(make_table, make_metrics) -> None:
    rows = _rows(make_table, make_metrics)
    assert rows["termination"].tolist() == ["finished", "crashed", "finished", "timeout"]
    assert rows["crash_with"].tolist() == ["none", "ground", "none", "none"]
    assert rows["lap_time"][0] == pytest.approx(2.0) and rows["lap_time"][2] == pytest.approx(2.4)
    assert math.isnan(rows["lap_time"][1]) and math.isnan(rows["lap_time"][3])
    assert rows["time_s"][3] == pytest.approx(4.0)


def test_case_summary_counts_and_distributions(make_table, make_metrics) -> None:
    s = summarize_case(_rows(make_table, make_metrics), CASE)
    assert s["episodes"] == 4 and s["tracks"] == 4
    assert s["success"]["successes"] == 2 and s["success"]["rate"] == 0.5
    assert s["terminations"] == {"finished": 2, "crashed": 1, "timeout": 1, "out_of_bounds": 0,
                                 "invalid_action": 0}
    assert s["crash_with"]["ground"] == 1 and s["crash_with"]["tree"] == 0
    assert s["lap_time"]["n"] == 2 and s["lap_time"]["mean"] == pytest.approx(2.2)
    assert s["top_speed_kmh"] == pytest.approx(13.0 * 3.6)  # speed_max = 10, 11, 12, 13 m/s


def test_pool_and_markdown_table(make_table, make_metrics) -> None:
    a = summarize_case(_rows(make_table, make_metrics), CASE)
    b = summarize_case(_rows(make_table, make_metrics), {**CASE, "case": "level-2", "level": 2})
    pool = summarize_pool("hard", [a, b])
    assert pool["success"]["successes"] == 4 and pool["success"]["trials"] == 8
    md = format_summary_table({"cases": [a, b], "pools": [pool]})
    lines = md.splitlines()
    assert len(lines) == 5 and lines[1].startswith("|---")
    # 2 of 4: Wilson (0.150, 0.850); lap time 2.20 s; top speed 46.8 km/h; margin median 1.00 m
    assert lines[2] == "| levels | level-1 | 4 | 0.50 [0.15, 0.85] | 2.20 | 46.8 | 1.00 |"
    assert lines[4].startswith("| hard | **all** (pooled) | 8 | 0.50 [0.22, 0.78] |")


def test_episodes_csv_round_trip(tmp_path, make_table, make_metrics) -> None:
    path = write_episodes_csv(tmp_path / "episodes.csv", [_rows(make_table, make_metrics), _rows(make_table, make_metrics)])
    with path.open() as f:
        got = list(csv.DictReader(f))
    assert len(got) == 8 and list(got[0]) == list(EPISODE_COLUMNS)
    assert got[1]["termination"] == "crashed" and got[1]["lap_time"] == "" and got[0]["lap_time"] == "2"
    assert got[0]["track"] == "" and got[0]["level"] == "1"
