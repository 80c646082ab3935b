"""Figures on synthetic data, the training-log reader, and the self-contained HTML report."""

import base64
from html.parser import HTMLParser

import numpy as np
import pytest
import torch

from dronerace.app import plots
from dronerace.errors import DroneraceError
from dronerace.evaluate.recording import Trajectory
from dronerace.evaluate.report import FigureEntry, build_report
from dronerace.evaluate.stats import wilson_interval
from dronerace.evaluate.training import read_scalars

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _traj(offset: float, termination: int = 0) -> Trajectory:
    t = torch.linspace(0, 1, 20)
    pos = torch.stack([10 * t, offset + torch.sin(3 * t), 1.5 + t], 1)
    return Trajectory(env=0, index=0, pos_w=pos, speed=5 + 10 * t, termination=termination)


def _drawer(ax, view: str) -> None:
    ax.plot([0, 10], [0, 0] if view == "top" else [1.5, 1.5], "s", color="0.4")


def _figure_entries(tmp_path):
    success = [wilson_interval(9, 10), wilson_interval(4, 10)]
    values = {k: [np.random.default_rng(i).normal(1.0, 0.2, 30) for i in range(2)]
              for k in plots.VIOLIN_PANELS}
    made = {
        "violins": plots.metric_violins(["1", "2"], values, success),
        "bars": plots.success_bars(["kebab", "circle"], success),
        "track": plots.trajectory_figure(_drawer, [_traj(0), _traj(1, termination=1)], "kebab"),
        "levels": plots.level_samples_figure([_drawer] * 3, [[_traj(0)], [_traj(1)], []],
                                               ["level 1", "level 2", "level 3"]),
    }
    return [FigureEntry(plots.save_png(fig, tmp_path / f"{name}.png"), name, f"the {name} figure")
            for name, fig in made.items()]


def test_figures_are_column_sized_pngs(tmp_path) -> None:
    from PIL import Image

    for entry in _figure_entries(tmp_path):
        data = entry.path.read_bytes()
        assert data.startswith(PNG_MAGIC)
        w, h = Image.open(entry.path).size
        # 3.5 in at 200 dpi, give or take the tight bounding box
        assert 550 <= w <= 800, (entry.title, w)


def test_paths_are_drawn_one_point_per_step_of_arc_length() -> None:
    x = np.arange(8) * 0.125  # eight points 1/8 m apart on a line, exact in binary
    line = np.stack([x, np.zeros(8)], 1)
    assert plots._path_points(line, 0.25).tolist() == [0, 2, 4, 6, 7]  # the last one is always kept
    assert plots._path_points(line[:7], 0.25).tolist() == [0, 2, 4, 6]
    hover = np.zeros((50, 2))  # no arc length: the first and the last point
    assert plots._path_points(hover, 0.25).tolist() == [0, 49]
    zigzag = np.array([[0.0, 0.0], [0.3, 0.4], [0.0, 0.8], [0.3, 1.2]])  # 0.5 m legs
    assert plots._path_points(zigzag, 0.25).tolist() == [0, 1, 2, 3]


def test_violin_panels_and_success_overlay() -> None:
    success = [wilson_interval(9, 10), wilson_interval(4, 10)]
    values = {"safety_margin": [np.array([1.0, 2.0, 3.0]), np.array([0.5])],
              "speed_max": [np.array([10.0, 12.0]), np.array([np.nan, 9.0, 11.0])]}
    fig = plots.metric_violins(["1", "2"], values, success)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in visible] == ["safety margin [m]", "max speed [m/s]", "success rate"]
    rate_line = visible[2].lines[0]
    assert rate_line.get_ydata().tolist() == [0.9, 0.4]


def test_report_embeds_every_figure(tmp_path) -> None:
    entries = _figure_entries(tmp_path)
    summary = {"suite": "levels", "policy": "scripted", "device": "cpu", "seed": 0, "quick": True,
               "cases": [], "pools": []}
    path = build_report(tmp_path / "report.html", summary, entries, notes=["wall 1 s"])

    class Imgs(HTMLParser):
        srcs: list[str] = []

        def handle_starttag(self, tag, attrs):
            if tag == "img":
                self.srcs.append(dict(attrs)["src"])

    parser = Imgs()
    parser.feed(path.read_text())
    assert len(parser.srcs) == len(entries) == 4
    for src in parser.srcs:
        head, data = src.split(",", 1)
        assert head == "data:image/png;base64"
        assert base64.b64decode(data).startswith(PNG_MAGIC)
    assert "wall 1 s" in path.read_text()


def test_training_curves_from_csv(tmp_path) -> None:
    (tmp_path / "log.csv").write_text(
        "iteration,Train/mean_episode_length,Episode_Reward/collision\n0,40,-10\n1,50,-5\n2,60,\n")
    scalars = read_scalars(tmp_path)
    steps, vals = scalars["Train/mean_episode_length"]
    assert steps.tolist() == [0, 1, 2] and vals.tolist() == [40, 50, 60]
    fig = plots.training_figure(scalars)
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert titles == ["Train/mean_episode_length", "Episode_Reward/collision"]


def test_training_curves_from_tensorboard(tmp_path) -> None:
    from torch.utils.tensorboard import SummaryWriter

    with SummaryWriter(str(tmp_path / "run")) as w:
        for i in range(3):
            w.add_scalar("Train/mean_reward", float(i * i), i)
            w.add_scalar("Episode_Reward/waypoint", 0.5 * i, i)
    scalars = read_scalars(tmp_path)
    assert scalars["Train/mean_reward"][1].tolist() == [0.0, 1.0, 4.0]
    fig = plots.training_figure(scalars)
    assert [ax.get_title() for ax in fig.axes if ax.get_visible()] == [
        "Train/mean_reward", "Episode_Reward/waypoint"]


def test_training_log_errors(tmp_path) -> None:
    with pytest.raises(DroneraceError, match="not found"):
        read_scalars(tmp_path / "missing")
    with pytest.raises(DroneraceError, match="no TensorBoard event file and no CSV"):
        read_scalars(tmp_path)
    (tmp_path / "bad.csv").write_text("iteration,x\n0,abc\n")
    with pytest.raises(DroneraceError, match="not a numeric training log"):
        read_scalars(tmp_path)
    assert plots.training_figure({}) is None
    fallback = plots.training_figure({"Loss/value": (np.arange(2), np.arange(2))})
    assert [ax.get_title() for ax in fallback.axes if ax.get_visible()] == ["Loss/value"]
