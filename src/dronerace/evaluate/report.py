"""The markdown results table and the self-contained ``report.html`` of an evaluation run."""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from dronerace.atomic import write_atomic
from dronerace.evaluate.metrics import OUTCOME_NAMES


@dataclass(frozen=True)
class FigureEntry:
    """A PNG of the run directory and what it shows."""

    path: Path
    title: str
    caption: str


@dataclass(frozen=True)
class ReplayLink:
    """A recorded episode's viewer, linked from the report."""

    suite: str
    case: str
    href: str
    """relative to the report (``replays/<id>.html``)."""
    label: str


def format_summary_table(summary: dict) -> str:
    """Markdown results table: one row per case, then one per pooled group (e.g. hard tracks).

    Columns: success rate with its 95 % Wilson interval, mean lap time of the finished episodes,
    top speed (fastest substep of any episode) and median safety margin (body centre).
    """
    lines = ["| suite | case | episodes | success rate [95 % CI] | lap time [s] | top speed [km/h] "
             "| safety margin [m] |", "|---|---|---|---|---|---|---|"]
    for c in summary["cases"]:
        lines.append(f"| {c['suite']} | {c['case']} | {c['episodes']} | {_rate(c['success'])} "
                     f"| {_num(c['lap_time']['mean'], 2)} | {_num(c['top_speed_kmh'], 1)} "
                     f"| {_num(c['safety_margin']['median'], 2)} |")
    for g in summary.get("pools", []):
        lines.append(f"| {g['name']} | **all** (pooled) | {g['success']['trials']} | {_rate(g['success'])} "
                     f"| | {_num(g['top_speed_kmh'], 1)} | |")
    return "\n".join(lines)


def build_report(path: Path, summary: dict, figures: Sequence[FigureEntry], notes: Sequence[str] = (),
                 replays: Sequence[ReplayLink] = ()) -> Path:
    """Write one HTML file with the tables and every figure embedded as a base64 PNG.

    It needs no server and no other file: ``notes`` are short run facts (wall time, device).
    ``replays`` (``eval --record``) add a section linking each case to its replay viewers, files
    beside the report; without them the report is unchanged.

    Raises:
        DroneraceError: the file cannot be written (a full disk: "no space left on device writing
            PATH"); the write is atomic, so no truncated report is left behind.
    """
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>dronerace evaluation: {html.escape(str(summary['suite']))}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>dronerace evaluation &mdash; suite <code>{html.escape(str(summary['suite']))}</code></h1>",
        _facts(summary, notes),
        "<h2>Results</h2>", _results_table(summary), "<h2>Terminations</h2>", _termination_table(summary),
    ]
    if replays:
        parts += ["<h2>Replays</h2>", _replay_table(replays)]
    parts.append("<h2>Figures</h2>")
    for fig in figures:
        data = base64.b64encode(fig.path.read_bytes()).decode("ascii")
        parts.append(f'<figure><img alt="{html.escape(fig.title)}" src="data:image/png;base64,{data}">'
                     f"<figcaption><b>{html.escape(fig.title)}.</b> {html.escape(fig.caption)}"
                     "</figcaption></figure>")
    parts.append("</body></html>")
    return write_atomic(path, "\n".join(parts) + "\n")  # a full disk leaves no truncated report


TOP_PARTS = 3
"""Parts of a track file named in the termination table's last column, most hit first."""

_CSS = ("body{font-family:system-ui,sans-serif;max-width:60em;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
        "th,td{border:1px solid #ccc;padding:0.25em 0.6em;text-align:right}"
        "th:first-child,td:first-child{text-align:left}th{background:#f3f3f3}"
        "figure{display:inline-block;vertical-align:top;margin:1em;max-width:28em}"
        "img{width:100%}figcaption{font-size:0.85em}code{background:#f3f3f3;padding:0 0.2em}")


def _facts(summary: dict, notes: Sequence[str]) -> str:
    facts = [f"policy <code>{html.escape(str(summary['policy']))}</code>",
             f"device <code>{html.escape(str(summary['device']))}</code>",
             f"seed {summary['seed']}", "quick" if summary["quick"] else "full size"]
    facts += [html.escape(n) for n in notes]
    return "<p>" + " &middot; ".join(facts) + "</p>"


def _results_table(summary: dict) -> str:
    head = ("suite", "case", "episodes", "success [95 % CI]", "lap time mean [s]", "top speed [km/h]",
            "speed max median [m/s]", "margin median [m]", "body margin median [m]")
    rows = [[c["suite"], c["case"], c["episodes"], _rate(c["success"]), _num(c["lap_time"]["mean"], 2),
             _num(c["top_speed_kmh"], 1), _num(c["speed_max"]["median"], 2),
             _num(c["safety_margin"]["median"], 2), _num(c["safety_margin_body"]["median"], 2)]
            for c in summary["cases"]]
    rows += [[g["name"], "all (pooled)", g["success"]["trials"], _rate(g["success"]), "",
              _num(g["top_speed_kmh"], 1), "", "", ""] for g in summary.get("pools", [])]
    return _table(head, rows)


def _termination_table(summary: dict) -> str:
    modes = list(OUTCOME_NAMES.values())
    crash = list(summary["cases"][0]["crash_with"]) if summary["cases"] else []
    head = ("suite", "case", *modes, *(f"crash: {c}" for c in crash), f"hit most (track files, top {TOP_PARTS})")
    rows = [[c["suite"], c["case"], *(c["terminations"][m] for m in modes), *(c["crash_with"][k] for k in crash),
             ", ".join(f"{part} {n}" for part, n in list(c.get("crash_part", {}).items())[:TOP_PARTS])]
            for c in summary["cases"]]
    return _table(head, rows)


def _replay_table(replays: Sequence[ReplayLink]) -> str:
    cases: dict[tuple[str, str], list[ReplayLink]] = {}
    for link in replays:
        cases.setdefault((link.suite, link.case), []).append(link)
    out = ["<table><tr><th>suite</th><th>case</th><th>recorded episodes</th></tr>"]
    for (suite, case), links in cases.items():
        anchors = " &middot; ".join(f'<a href="{html.escape(x.href)}">{html.escape(x.label)}</a>' for x in links)
        out.append(f"<tr><td>{html.escape(suite)}</td><td>{html.escape(case)}</td>"
                   f'<td style="text-align:left">{anchors}</td></tr>')
    return "\n".join(out) + "</table>"


def _table(head: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    out = ["<table><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in r) + "</tr>" for r in rows]
    return "\n".join(out) + "</table>"


def _rate(p: dict) -> str:
    return f"{p['rate']:.2f} [{p['ci_low']:.2f}, {p['ci_high']:.2f}]"


def _num(x: float | None, digits: int) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"
