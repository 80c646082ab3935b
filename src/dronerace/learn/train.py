"""``dronerace train``: a resumable PPO run in a run directory.

The run directory (its layout, lock, logs and saved config) is :mod:`dronerace.learn.run_dir`; this
module is the training session that runs in it.

A checkpoint holds the models, the optimizer, the value normalizer, the learning rate, the
iteration count and the states of every generator (env, latent noise, policy noise /
minibatches), so ``resume=RUN_DIR`` continues exactly where the checkpoint was taken. Ctrl-C
(or SIGTERM) saves the last completed iteration and raises KeyboardInterrupt; further Ctrl-Cs
until that save is written are ignored.
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict
from tqdm import tqdm

from dronerace.atomic import WriteError
from dronerace.cfg import clip, to_dict, update
from dronerace.env.memory import check_memory, env_bytes, scene_prims
from dronerace.errors import DroneraceError
from dronerace.learn.analytic import AnalyticRunner
from dronerace.learn.checkpoint import (
    atomic_save,
    checkpoint_path,
    latest_checkpoint,
    list_checkpoints,
    load_checkpoint,
    prune_checkpoints,
    remove_partial_saves,
)
from dronerace.learn.config import EncoderKind, TrainCfg, load_train_cfg
from dronerace.learn.curriculum import DensityCurriculum
from dronerace.learn.depth_features import FlatDepth
from dronerace.learn.encoded_env import EncodedEnv, feature_dim
from dronerace.learn.encoder import VAE, load_dce
from dronerace.learn.models import init_parameters
from dronerace.learn.run_dir import RunLog, default_run_dir, load_run_cfg, progress_lines, run_lock
from dronerace.learn.runner import FIRST_EPISODE_FINISH, IterationStats, RandomizingRunner
from dronerace.learn.shipped import checkpoint_file
from dronerace.learn.signals import device_scope, held
from dronerace.learn.warm_start import warm_start
from dronerace.sim.device import resolve_device

EnvFactory = Callable[[TrainCfg, int, str, int], tuple[VecEnv, torch.Generator]]
"""(cfg, num_envs, device, seed) -> (an rsl_rl VecEnv with ``randomize()``, the env's generator)."""

_STREAM = {"env": 0, "latent": 1, "policy": 2}


# grad on whatever the thread's mode: a Ctrl-C that lands inside a ``no_grad`` or ``inference_mode``
# entry of an earlier call in this process (train, interrupt, train again) leaves it off, and every
# later update would fail; the caller's mode is back on return
@torch.inference_mode(False)
@torch.enable_grad()
def train(config: str = "cpu", overrides: list[str] | None = None, resume: Path | None = None,
          run_dir: Path | None = None, device: str = "cpu", seed: int | None = None, *,
          env_factory: EnvFactory | None = None) -> Path:
    """Train (or resume) a policy; returns the run directory.

    Args:
        config: train preset name (``state``, ``depth``, ``depth_long``, ``depth_union_wide``: the shipped
            chain; ``dronerace train --help`` lists them all) or YAML path; ignored on resume
            (the run's config.yaml; the CLI refuses ``--config`` with ``--resume``).
        overrides: ``key.sub=value`` items on top of the preset (on resume: on top of the saved
            config, only :data:`dronerace.learn.run_dir.RESUMABLE_RUN_FIELDS`, e.g. ``run.iterations=2000``
            to extend a run).
        resume: a run directory; continues from its newest checkpoint.
        run_dir: where a new run goes (default ``runs/<config>-<time>``); must not hold checkpoints;
            refused with ``resume`` (a run stays in its directory). Created only once the config is valid.
        device: torch device (``cuda:LOCAL_RANK`` under torchrun).
        seed: replaces ``run.seed`` of a new run.
        env_factory: builds the env (default: :func:`make_env`, the racing env); tests pass a fake.
    """
    overrides = list(overrides or [])
    device = str(resolve_device(distributed_device(device)))
    if resume is not None and seed is not None:
        raise DroneraceError("--seed cannot change a resumed run (its generators continue from the checkpoint)")
    if resume is not None and run_dir is not None:
        raise DroneraceError(f"--run-dir cannot be given with --resume: a resumed run stays in its own "
                             f"directory ({clip(str(resume))}); to start a new run elsewhere from its checkpoint, use "
                             "--run-dir with policy.warm_start=CHECKPOINT instead of --resume")
    if resume is None:
        run_dir = Path(run_dir) if run_dir is not None else default_run_dir(config)
        cfg = load_train_cfg(config, overrides)  # before the run directory exists: a refused config makes none
        if seed is not None:
            cfg = update(cfg, {"run": {"seed": seed}}, "--seed")
        check_train_memory(cfg, device)
    else:
        run_dir = Path(resume)
        if not (run_dir / "config.yaml").is_file():
            raise DroneraceError(f"{clip(str(run_dir))}: not a run directory (no config.yaml)")
    with run_lock(run_dir) if _rank() == 0 else contextlib.nullcontext():  # the other ranks share the run
        remove_partial_saves(run_dir)
        if resume is not None:
            cfg = load_run_cfg(run_dir, overrides)
            check_train_memory(cfg, device)
            progress_lines(run_dir / "progress.jsonl")  # a damaged file is refused before the env is built
            path = latest_checkpoint(run_dir)
            state = load_checkpoint(path, device)
            bad = _nonfinite(state)
            if bad:
                raise DroneraceError(
                    f"{clip(str(path))}: {_listed(bad)} not finite (saved by a run that diverged); --resume would "
                    f"diverge again at once. Start a new run from an older, finite checkpoint with a lower learning "
                    f"rate: --config {clip(str(run_dir / 'config.yaml'))} policy.warm_start=CHECKPOINT "
                    "ppo.learning_rate=...")
        else:
            if list_checkpoints(run_dir):
                raise DroneraceError(f"{clip(str(run_dir))}: already holds checkpoints; continue it with "
                                     f"--resume {clip(str(run_dir))}")
            state = None
        if cfg.run.torch_threads:
            torch.set_num_threads(cfg.run.torch_threads)
        try:
            return _Session(cfg, run_dir, device, env_factory or make_env, state).run()
        finally:
            _end_distributed()


def _end_distributed() -> None:
    """Tear down torchrun's process group on this rank: a gloo group left to the interpreter's exit can
    abort the rank ("terminate called without an active exception"), and the launcher then kills the
    others, so a finished run would exit non-zero. No barrier: the ranks ran the same collectives."""
    if torch.distributed.is_available() and torch.distributed.is_initialized():
        torch.distributed.destroy_process_group()


BYTES_PER_SAMPLE = 1024
"""Per sample of a training rollout (num_envs x ppo.num_steps_per_env): rsl_rl's storage of the
observation groups, actions, rewards, values and the policy's distribution (measured from its
tensors: 485 B on the state preset, 741 B with the 36x64 camera's DCE latent)."""


def train_bytes(cfg: TrainCfg) -> int:
    """Estimated bytes of a training run of ``cfg``: its env batch and one rollout's storage (with the
    flat-depth encoder, a feature per camera pixel per sample at most)."""
    per_sample = BYTES_PER_SAMPLE
    if cfg.env.obs.camera and cfg.encoder.kind is EncoderKind.FLAT:
        per_sample += 4 * cfg.env.camera.width * cfg.env.camera.height
    samples = cfg.num_envs * cfg.ppo.num_steps_per_env
    return env_bytes(cfg.env, cfg.num_envs, scene_prims(cfg.env)) + samples * per_sample


def check_train_memory(cfg: TrainCfg, device: str | torch.device) -> None:
    """Refuse a training run whose :func:`train_bytes` exceed the machine's limit, before its env exists.

    Raises:
        DroneraceError: naming the envs, the camera, the estimate and the limit.
    """
    camera = f", {cfg.env.camera.width}x{cfg.env.camera.height} camera" if cfg.env.obs.camera else ""
    check_memory(train_bytes(cfg), f"training with {cfg.num_envs} envs x {cfg.ppo.num_steps_per_env} steps"
                                   f"{camera}", device, "lower num_envs, ppo.num_steps_per_env or the camera's size")


def make_env(cfg: TrainCfg, num_envs: int, device: str, seed: int) -> tuple[VecEnv, torch.Generator]:
    """The racing env as an rsl_rl VecEnv, and the generator of all its randomness."""
    from dronerace.env.racing_env import RacingEnv
    from dronerace.env.vec_env import RslRlVecEnv

    env = RacingEnv(cfg.env, num_envs, device, seed)
    return RslRlVecEnv(env), env.generator


def build_encoder(cfg: TrainCfg, height: int, width: int, generator: torch.Generator) -> VAE:
    """The frozen DCE: from ``encoder.weights`` or, when empty, randomly initialized (with a warning)."""
    if cfg.encoder.weights:
        return load_dce(cfg.encoder.weights)
    print("dronerace: warning: encoder.weights is empty, using a randomly initialized frozen encoder "
          "(only useful for plumbing tests; run `dronerace pretrain-encoder`)", file=sys.stderr)
    with device_scope(generator.device):
        vae = VAE(height, width)
    init_parameters(vae, generator)
    return vae


class _Session:
    """One start of a run: builds everything, restores a checkpoint, loops, saves."""

    def __init__(self, cfg: TrainCfg, run_dir: Path, device: str, env_factory: EnvFactory,
                 state: dict | None) -> None:
        self.cfg, self.run_dir, self.device = cfg, run_dir, device
        rank = _rank()
        self.main = rank == 0
        self.env, env_generator = env_factory(cfg, cfg.num_envs, device, _seed(cfg.run.seed, rank, _STREAM["env"]))
        self.generators = {"env": env_generator} | {
            name: torch.Generator(device).manual_seed(_seed(cfg.run.seed, rank, _STREAM[name]))
            for name in ("latent", "policy")}
        self.track_state = env_generator.get_state()
        self.curriculum = self._curriculum(state)
        with torch.inference_mode():
            self.env.randomize()
        obs = self.env.get_observations()
        self.flat, self.vae = None, None
        if "depth" in obs and cfg.encoder.kind is EncoderKind.FLAT:
            self.flat = FlatDepth(*obs["depth"].shape[-2:], max_depth=cfg.env.camera.max_depth, near=cfg.encoder.near)
        else:
            self.vae = self._encoder(obs, state)
        features = self.flat if self.flat is not None else (self.vae.encoder.to(device) if self.vae else None)
        self.obs_dims = {("latent" if k == "depth" else k): (feature_dim(features) if k == "depth" else int(v.shape[-1]))
                         for k, v in obs.items()}
        self.encoded = EncodedEnv(self.env, features, cfg.encoder.sample_latent,
                                  self.generators["latent"], cfg.encoder.batch_size)
        runner = AnalyticRunner if cfg.analytic.enabled else RandomizingRunner
        self.runner = runner(self.encoded, cfg, self.generators["policy"], device)
        if state is not None:
            self._restore(state)
        else:
            if cfg.policy.warm_start:
                warm_start(self.runner.alg, checkpoint_file(cfg.policy.warm_start), self.obs_dims,
                           self.runner.cfg["obs_groups"], keep_std=cfg.policy.warm_start_std)
            if self.runner.is_distributed:
                self.runner.alg.broadcast_parameters()
        self.snapshot = self._checkpoint()
        self._on_disk = self.snapshot["iter"] if state is not None else None
        """the iteration whose checkpoint file holds :attr:`snapshot` already (the one resumed from,
        or the last one :meth:`_save` wrote): saving it again would rewrite that file for nothing."""

    def _curriculum(self, state: dict | None) -> DensityCurriculum | None:
        """The density curriculum (resumed at the checkpoint's level), applied to the env; None when off."""
        if not self.cfg.curriculum.enabled:
            return None
        self.racing = getattr(self.env, "env", None)
        if not hasattr(self.racing, "set_obstacle_density"):
            raise DroneraceError("curriculum.enabled: needs the racing env (its obstacle density)")
        curriculum = DensityCurriculum(self.cfg.curriculum, self.cfg.env.world.obstacles.density_scale)
        if state is not None and "curriculum_level" in state:
            curriculum.level = float(state["curriculum_level"])
        self.racing.set_obstacle_density(curriculum.density_scale)
        return curriculum

    def _step_curriculum(self, stats: IterationStats) -> None:
        """Move the density bound after an iteration; it is logged as ``Curriculum/density_max``."""
        if self.curriculum is None:
            return
        level = self.curriculum.update(stats.episodes.get(FIRST_EPISODE_FINISH))
        self.racing.set_obstacle_density(self.curriculum.density_scale)
        stats.episodes["Curriculum/density_max"] = level

    def _encoder(self, obs: TensorDict, state: dict | None) -> VAE | None:
        if "depth" not in obs:
            return None
        if state is not None and "encoder_state_dict" in state:  # a resume needs no weight file
            vae = VAE(*state["encoder_resolution"])
            vae.encoder.load_state_dict(state["encoder_state_dict"])
            return vae
        height, width = obs["depth"].shape[-2:]
        return build_encoder(self.cfg, height, width, self.generators["latent"])

    def run(self) -> Path:
        cfg, runner = self.cfg, self.runner
        start_it = runner.current_learning_iteration
        if start_it >= cfg.run.iterations:
            print(f"dronerace: {self.run_dir} already ran {start_it} of {cfg.run.iterations} iterations "
                  "(raise run.iterations to continue)", file=sys.stderr)
            return self.run_dir
        try:
            log = RunLog(self.run_dir, cfg, self.device, start_it) if self.main else None
        except WriteError as exc:
            raise self._write_failed(exc) from None
        bar = tqdm(total=cfg.run.iterations, initial=start_it, unit="it", dynamic_ncols=True,
                   disable=not (cfg.run.progress_bar and self.main), desc=self.run_dir.name)
        interrupts, failed = _Interrupts(), True
        try:
            interrupts.install()
            while runner.current_learning_iteration < cfg.run.iterations:
                stats = runner.iterate()
                # the bookkeeping takes locks (TensorBoard's queue, tqdm's refresh): a KeyboardInterrupt inside
                # threading.Condition.wait breaks one, and the run would end in "release unlocked lock"
                with held(deliver=True):
                    self._step_curriculum(stats)
                    snapshot = self._checkpoint()
                    diverged = _divergence(stats, snapshot)
                    if diverged:
                        self._save()  # self.snapshot still holds the last finite iteration
                        raise DroneraceError(self._diverged(diverged))
                    it = runner.current_learning_iteration
                    if log is not None:
                        log.write(it, stats, runner.alg.get_policy().distribution.std.mean().item())
                    self.snapshot = snapshot
                    bar.update(1)
                    bar.set_postfix(_postfix(stats), refresh=False)
                    if it % cfg.run.save_interval == 0:
                        self._save()
            with held(deliver=True):
                self._save()
            failed = False
        except KeyboardInterrupt:
            interrupts.disarm()  # a KeyboardInterrupt raised without a signal: later Ctrl-Cs wait too
            with held(deliver=False):  # a second Ctrl-C must not abort the save of the first
                try:
                    self._save()
                except WriteError as exc:
                    raise self._write_failed(exc, "interrupted, but ") from None
            print(f"\ndronerace: interrupted; saved iteration {self.snapshot['iter']} to {self.run_dir}; "
                  f"continue with --resume {self.run_dir}", file=sys.stderr)
            raise
        except WriteError as exc:
            raise self._write_failed(exc) from None
        finally:
            interrupts.disarm()  # closing the logs takes locks too; the run's end is on its way
            bar.close()
            if log is not None:
                log.close(quiet=failed)  # a failure in flight is the error to report, not a second one
            interrupts.restore()
        return self.run_dir

    def _diverged(self, what: str) -> str:
        """The message of a diverged run, whose last finite iteration :meth:`_save` just saved."""
        path = clip(str(checkpoint_path(self.run_dir, self.snapshot["iter"])))  # a run directory can be long
        analytic = self.cfg.analytic.enabled  # its learning rate is its own, and fixed
        field, rate = ("analytic", self.cfg.analytic.learning_rate) if analytic else ("ppo", self.cfg.ppo.learning_rate)
        return (f"training diverged at iteration {self.runner.current_learning_iteration}: {what} not finite; "
                f"the last finite iteration ({self.snapshot['iter']}) is saved in {path}. --resume keeps the "
                f"learning rate and would diverge again: start a new run from that checkpoint with a lower one, "
                f"e.g. dronerace train --config {clip(str(self.run_dir / 'config.yaml'))} policy.warm_start={path} "
                f"{field}.learning_rate={rate / 3:.3g}" + ("" if analytic else " (or ppo.schedule=adaptive)"))

    def _write_failed(self, exc: WriteError, prefix: str = "") -> WriteError:
        """``exc`` with what the run kept and how to go on."""
        kept = list_checkpoints(self.run_dir) if self.main else []
        run_dir = clip(str(self.run_dir))
        then = (f"{run_dir} keeps its last good checkpoint {kept[-1].name}; free some space, then continue "
                f"with --resume {run_dir}") if kept else "no checkpoint was written; free some space and start again"
        return WriteError(f"{prefix}{exc}; {then}")

    def _checkpoint(self) -> dict:
        """A detached copy of the training state at the end of the last completed iteration."""
        state = copy.deepcopy(self.runner.training_state())
        own = {"generator_states": {k: g.get_state() for k, g in self.generators.items()},
               "track_generator_state": self.track_state}
        state |= {"iter": self.runner.current_learning_iteration, "infos": None, "config": to_dict(self.cfg),
                  "obs_dims": self.obs_dims} | own
        if self.runner.is_distributed:
            # every rank's generators, so that a resume continues each rank's own streams (the top-level
            # fields are rank 0's, as in a single-process checkpoint)
            ranks: list[dict | None] = [None] * self.runner.gpu_world_size
            torch.distributed.all_gather_object(ranks, own)
            state["rank_states"] = ranks
        if self.vae is not None:
            state["encoder_state_dict"] = copy.deepcopy(self.vae.encoder.state_dict())
            state["encoder_resolution"] = list(self.vae.resolution)
        if self.flat is not None:
            state["depth_features"] = self.flat.spec()
        if self.curriculum is not None:
            state["curriculum_level"] = self.curriculum.level
        return state

    def _save(self) -> None:
        """Write :attr:`snapshot`, unless its iteration's checkpoint holds it already (a resume that
        diverges or is interrupted before its first iteration leaves the file it resumed from alone)."""
        path = checkpoint_path(self.run_dir, self.snapshot["iter"])
        if not self.main or (self._on_disk == self.snapshot["iter"] and path.is_file()):
            return
        atomic_save(self.snapshot, path)
        self._on_disk = self.snapshot["iter"]
        prune_checkpoints(self.run_dir, self.cfg.run.keep_checkpoints)

    def _restore(self, state: dict) -> None:
        runner = self.runner
        saved = state.get("obs_dims")
        if saved is not None and saved != self.obs_dims:
            raise DroneraceError(f"{clip(str(self.run_dir))}: the checkpoint's observation sizes {saved} differ from "
                                 f"the env's {self.obs_dims} (was config.yaml edited, or the code changed?); it cannot "
                                 "resume. Start a new run from it with policy.warm_start=CHECKPOINT")
        try:  # a damaged or hand-edited checkpoint: a training state that does not fit this run
            runner.load_training_state(state)
            runner.current_learning_iteration = int(state["iter"])
            own = _rank_state(state, _rank(), runner.gpu_world_size, self.run_dir)
            gens = own["generator_states"]
            if self.cfg.run.naive:
                # the fixed tracks of a naive run: regenerate them from the saved pre-track state
                self.track_state = own["track_generator_state"]
                self.generators["env"].set_state(self.track_state.cpu())
                with torch.inference_mode():
                    self.env.randomize()
            for name, gen in self.generators.items():
                gen.set_state(gens[name].cpu())  # generator states are CPU byte tensors, even for CUDA
        except (KeyError, TypeError, ValueError, RuntimeError, IndexError, AttributeError) as exc:
            first = str(exc).splitlines()[0] if str(exc) else ""
            raise DroneraceError(
                f"{clip(str(latest_checkpoint(self.run_dir)))}: its training state is damaged and cannot resume "
                f"({type(exc).__name__}: {clip(first, 200)}); resume "
                "from an older checkpoint (move this one away) or start a new run from it with "
                "policy.warm_start=CHECKPOINT") from None


def _divergence(stats: IterationStats, snapshot: dict) -> str:
    """What went non-finite in an iteration (its losses, or any tensor or number of the checkpoint it
    would save: actor, critic, optimizer moments, value normalizer, learning rate, ...), '' if nothing.

    Checked before the iteration is logged or becomes the snapshot, so a diverged state is never
    written and checkpoint pruning never removes the last finite checkpoint.
    """
    bad = [f"Loss/{k} = {v}" for k, v in stats.losses.items() if not math.isfinite(v)]
    return _listed(bad + _nonfinite(snapshot))


def _listed(bad: list[str]) -> str:
    """The first few of ``bad`` and the verb: 'x is', 'x, y are' ('' for none)."""
    if not bad:
        return ""
    more = f" (and {len(bad) - 4} more)" if len(bad) > 4 else ""
    return ", ".join(bad[:4]) + more + (" is" if len(bad) == 1 else " are")


_STATE_NAMES = {"actor_state_dict": "parameter", "critic_state_dict": "critic parameter",
                "optimizer_state_dict": "optimizer", "value_normalizer_state_dict": "value normalizer",
                "encoder_state_dict": "encoder parameter"}
"""How a message names the tensors under a checkpoint's top-level keys."""


def _nonfinite(state: dict) -> list[str]:
    """The floating-point tensors and numbers of a checkpoint (its config aside) that hold a NaN or
    infinity, named e.g. ``parameter mlp.0.0.weight`` or ``value normalizer _var``."""
    bad: list[str] = []

    def walk(value: object, name: str) -> None:
        if isinstance(value, torch.Tensor):
            if (value.is_floating_point() or value.is_complex()) and not bool(torch.isfinite(value).all()):
                bad.append(name)
        elif isinstance(value, float):
            if not math.isfinite(value):
                bad.append(name)
        elif isinstance(value, dict):
            for key, item in value.items():
                walk(item, f"{name}{'.' if name[-1:] not in ('', ' ') else ''}{key}")
        elif isinstance(value, (list, tuple)):
            for i, item in enumerate(value):
                walk(item, f"{name}[{i}]")

    for key, value in state.items():
        if key != "config":
            walk(value, f"{_STATE_NAMES[key]} " if key in _STATE_NAMES else key)
    return bad


def _rank_state(state: dict, rank: int, world: int, run_dir: Path) -> dict:
    """Rank ``rank``'s generator states in a checkpoint (a single process saves rank 0's only).

    Raises:
        DroneraceError (on every rank alike): the checkpoint was written by fewer than ``world`` processes.
    """
    ranks = state.get("rank_states") or [state]
    if world > len(ranks):
        raise DroneraceError(
            f"{clip(str(run_dir))}: its checkpoint was written by {len(ranks)} "
            f"process{'es' if len(ranks) > 1 else ''}, so {world} processes cannot each continue their own "
            f"generators; resume it with at most {len(ranks)} (torchrun --nproc_per_node), or start a new run "
            "from it with policy.warm_start=CHECKPOINT")
    return state if rank == 0 else ranks[rank]


def _seed(seed: int, rank: int, stream: int) -> int:
    """Distinct generator seeds per stream and per distributed rank."""
    return (seed * 1_000_003 + rank * 7_919 + stream) % (2**63)


class _Interrupts:
    """SIGINT and SIGTERM (a scheduler's stop, ``kill``) raise KeyboardInterrupt in the main thread,
    once: every later one is ignored until :meth:`restore`, so that a second Ctrl-C anywhere while the
    first one unwinds to the interrupt save, or during that save, cannot abort it. A SIGINT that the
    process ignores (a job started with ``&`` from a script) stays ignored."""

    def __init__(self) -> None:
        self._armed = [True]  # list.pop is atomic, even for a handler that interrupts this one
        self._previous: dict[int, object] = {}

    def install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            if sig == signal.SIGINT and signal.getsignal(sig) == signal.SIG_IGN:
                continue
            self._previous[sig] = signal.signal(sig, self._handler)

    def _handler(self, signum: int, frame: object) -> None:
        try:
            self._armed.pop()
        except IndexError:
            return  # an interrupt is already under way: its save must finish
        raise KeyboardInterrupt

    def disarm(self) -> None:
        """From now on the signals are ignored (an interrupt is being handled, or the run is closing)."""
        self._armed.clear()

    def restore(self) -> None:
        """The handlers from before :meth:`install`."""
        while self._previous:
            sig, handler = self._previous.popitem()
            if handler is not None:
                signal.signal(sig, handler)


def distributed_device(device: str) -> str:
    """Under torchrun (WORLD_SIZE > 1) a bare ``cuda`` means this process's GPU ``cuda:LOCAL_RANK``."""
    if int(os.getenv("WORLD_SIZE", "1")) > 1 and device == "cuda":
        return f"cuda:{int(os.getenv('LOCAL_RANK', '0'))}"
    return device


def _rank() -> int:
    return int(os.getenv("RANK", "0"))


def _postfix(stats: IterationStats) -> dict[str, str]:
    out = {"sps": f"{stats.samples / (stats.collect_time + stats.learn_time):.0f}"}
    if "Train/mean_reward" in stats.episodes:
        out["reward"] = f"{stats.episodes['Train/mean_reward']:.2f}"
    return out
