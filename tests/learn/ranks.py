"""torchrun on CPU (gloo) for the learning tests: a tiny training whose every rank saves its weights
after each iteration, to ``{run}_rank{rank}_it{iteration}.pt``, on several ranks or in one process.

The script's processes import this module again and call :func:`main`, which patches the runner's
iteration to save what :func:`_saved` reads, then trains."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import torch

HERE = Path(__file__).parent

ENV = {"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
"""The processes' environment: one thread each (tiny tensors), nothing of the calling shell's."""

_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {here!r})
    from ranks import main
    main({overrides!r}, fake_env={fake_env!r})
""")


def torchrun(script: Path, *args: str, ranks: int = 2) -> subprocess.CompletedProcess:
    """``script`` on ``ranks`` torchrun processes (one node)."""
    return subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={ranks}",
                           str(script), *args], capture_output=True, text=True, timeout=240, env=ENV)


def alone(script: Path, *args: str) -> subprocess.CompletedProcess:
    """``script`` in one plain process (rank 0 of a world of 1)."""
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=120, env=ENV)


def script(tmp_path: Path, overrides: list[str], iterations: int, extra: tuple[str, ...] = (),
           fake_env: bool = True) -> Path:
    """A training script of ``iterations`` iterations that checkpoints each; its arguments: the run
    directory (also the prefix of the saved states), and ``resume`` to resume that run instead.

    Args:
        fake_env: the toy env of :mod:`fake_env` (False: the racing env, as the analytic learner needs).
    """
    path = tmp_path / f"run{iterations}.py"
    path.write_text(_SCRIPT.format(here=str(HERE), fake_env=fake_env,
                                   overrides=overrides + [f"run.iterations={iterations}", "run.save_interval=1",
                                                          *extra]))
    return path


def states(run: Path, rank: int, iterations: int) -> list[dict]:
    """What rank ``rank`` of ``run`` saved after each of its first ``iterations`` iterations."""
    return [torch.load(f"{run}_rank{rank}_it{i}.pt", weights_only=True) for i in range(1, iterations + 1)]


def same(a: dict, b: dict, *parts: str) -> bool:
    """The state dicts ``parts`` of two saved states bit-identical (none named: all of them, the episode
    counts aside)."""
    parts = parts or tuple(part for part in a if isinstance(a[part], dict))
    return all(torch.equal(a[part][k], b[part][k]) for part in parts for k in a[part])


# ---------------------------------------------------------------------- inside the script's processes

def _saved(runner, stats) -> dict:
    """The actor and value normalizer; the episodes logged (both ranks') and this rank's own; with the
    analytic critic its weights and Adam's moments (flat: ``{param index}.{name}``)."""
    state = {"actor": runner.alg.actor.state_dict(), "norm": runner.alg.value_normalizer.state_dict(),
             "episodes": torch.tensor([stats.episodes["Train/episodes"], stats.episodes["local_episodes"]])}
    critic = getattr(runner, "critic", None)
    if critic is not None:
        state["critic"] = critic.net.state_dict()
        state["critic_adam"] = {f"{i}.{name}": value for i, moments in critic.optimizer.state_dict()["state"].items()
                                for name, value in moments.items()}
    return state


def main(overrides: list[str], fake_env: bool) -> None:
    from dronerace.learn import runner
    from dronerace.learn.analytic import AnalyticRunner
    from dronerace.learn.train import train

    plain_summary = runner._EpisodeTracker.summary

    def summary(self):  # keep this rank's own episode count next to the summed one (read before the reset)
        local = float(self.finished[0])
        return plain_summary(self) | {"local_episodes": local}

    def recording(plain):
        def iterate(self):  # save this rank's weights and episode stats after each update
            stats = plain(self)
            torch.save(_saved(self, stats),
                       f"{sys.argv[1]}_rank{os.getenv('RANK', '0')}_it{self.current_learning_iteration}.pt")
            return stats
        return iterate

    runner._EpisodeTracker.summary = summary
    for cls in (runner.RandomizingRunner, AnalyticRunner):  # the analytic runner has its own iteration
        cls.iterate = recording(cls.__dict__["iterate"])
    factory = {}
    if fake_env:
        from fake_env import fake_factory
        factory["env_factory"] = fake_factory()
    if len(sys.argv) > 2 and sys.argv[2] == "resume":
        train("state", [o for o in overrides if o.startswith("run.")], resume=sys.argv[1], **factory)
    else:
        train("state", overrides, run_dir=sys.argv[1], **factory)
