"""Training configuration: a ``TrainCfg`` tree, presets in ``data/configs/train/*.yaml``, dotted overrides.

A train preset names its env preset (``env_preset``) and may override env fields under ``env:``.
It may also name a ``base:`` (another train preset), whose mapping it then only amends
(:func:`load_train_preset`). :func:`load_train_cfg` merges: defaults -> the env preset -> the train
preset (its base chain resolved) -> overrides (``ppo.learning_rate=3e-4``, ``env.rewards.weights.progress=0.5``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

from dronerace.cfg import (
    MAX_SEED,
    Retired,
    Validated,
    bounded,
    clip,
    find_preset,
    load_yaml,
    parse_overrides,
    shipped_presets,
    show,
    update_layers,
)
from dronerace.env.config import EnvCfg, env_preset_path, load_env_cfg
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.curriculum import CurriculumCfg
from dronerace.learn.shipped import shipped_stage


class Schedule(enum.Enum):
    """Learning-rate schedule."""

    ADAPTIVE = "adaptive"
    """rl_games' KL rule: lr / 1.5 if KL > 2 * desired_kl, lr * 1.5 if KL < desired_kl / 2, per minibatch."""
    FIXED = "fixed"
    """Constant learning rate."""


class Activation(enum.Enum):
    """Activation of the policy trunk."""

    ELU = "elu"
    RELU = "relu"
    TANH = "tanh"


class EncoderKind(enum.Enum):
    """How the depth image reaches the policy."""

    DCE = "dce"
    """The frozen DCE (paper): a 64-d latent per image."""
    FLAT = "flat"
    """No encoder: every pixel's nearness min(1, near / depth) is a policy input (``learn.depth_features``)."""


@dataclass
class EncoderCfg(Validated):
    """The depth features in front of the policy (frozen DCE or flat nearness); unused without a camera."""

    kind: EncoderKind = EncoderKind.DCE
    """dce (the paper's frozen encoder) or flat (the raw low-resolution image, no encoder)."""
    near: float = bounded(0.5, 1e-3, 100.0)
    """m, kind = flat: depth at and below which a pixel's nearness is 1."""
    weights: str = ""
    """VAE weights: a path to a ``pretrain-encoder`` output or an Aerial Gym state dict (270x480), or
    the bare name of a shipped encoder (``dce_cpu_36x64``). Empty: a randomly initialized frozen
    encoder (plumbing tests only; a warning is printed)."""
    sample_latent: bool = True
    """Training: feed z ~ N(mean, exp(logvar)) (the paper, "this sampling makes the policy stochastic");
    False: feed the mean. Evaluation (load_policy) always feeds the mean."""
    batch_size: int = bounded(512, 1, 1 << 16)
    """Images per encoder forward pass (bounds memory at 270x480)."""


class Precision(enum.Enum):
    """Number format of the policy trunk's matrix products while training."""

    FLOAT32 = "float32"
    """Every product in float32 (the paper; the shipped policy was trained so)."""
    BFLOAT16 = "bfloat16"
    """The trunk's Linear layers under ``torch.autocast`` in bfloat16 (float32 weights, optimizer and
    heads): 4-5x the float32 matmul rate on CPUs with AVX512-BF16 or AMX and on recent GPUs, slower
    where bfloat16 is emulated (docs/learning.md, *Precision*)."""


@dataclass
class PolicyCfg(Validated):
    """Actor-critic MLP (reference §12.2)."""

    hidden_dims: tuple[int, ...] = bounded((256, 128, 128, 64), 1, 4096)
    """Trunk layer widths; an activation follows every layer."""
    activation: Activation = Activation.ELU
    """Trunk activation: elu (paper), relu or tanh."""
    init_log_std: float = bounded(0.0, -5.0, 2.0)
    """Initial state-independent log-std of every action (0 = std 1, the original)."""
    train_precision: Precision = Precision.FLOAT32
    """The trunk's matmul format in training (rollout and update); a loaded policy (eval, fly,
    export, the Gymnasium env) always runs float32."""
    separate_critic: bool = False
    """False: the critic shares the trunk (rl_games ``separate: False``); True: own trunk of the same widths."""
    warm_start: str = ""
    """A training checkpoint whose actor (and value normalizer) start a new run: layers of equal shape are
    copied, the first layer's columns are matched by observation group and new groups' columns start at
    zero; a wider ``hidden_dims`` (same number of layers) keeps the old units first and starts every
    weight from a new unit to an old one at zero; so the new policy first acts exactly as the old one.
    A path, ``shipped`` (the shipped policy) or a packaged stage of the shipped chain, read from the
    installed package (``learn/shipped.py``): ``shipped:state``, ``shipped:depth_structured``, ... (the
    list: ``dronerace train --help``). Empty: random initialization."""
    warm_start_std: bool = True
    """With warm_start: keep the old policy's action std (True) or restart it at init_log_std (False,
    more exploration than a converged policy has)."""

    RETIRED_FIELDS: ClassVar[dict[str, Retired]] = {
        "privileged_critic": Retired(False, "experiments/README.md, row `depth_union_wide_pcritic`: the "
                                            "asymmetric critic measured there replaced this unmeasured one"),
        "critic_geometry": Retired(False, "experiments/README.md, row `depth_union_wide_pcritic`"),
        "critic_hidden_dims": Retired((), "experiments/README.md, row `depth_union_wide_pcritic`"),
        "warm_start_optimizer": Retired(False, "experiments/README.md, rows `depth_block`, optimizer continued "
                                               "and `depth_ground`, optimizer continued"),
    }

    def check(self, source: str, prefix: str) -> None:
        try:
            shipped_stage(self.warm_start)
        except DroneraceError as exc:
            raise ConfigError(f"{source}: {prefix}warm_start: {exc}") from None


@dataclass
class PPOCfg(Validated):
    """PPO hyperparameters; defaults are the paper's (reference §13)."""

    num_steps_per_env: int = bounded(1024, 1, 1 << 16)
    """Rollout horizon T [policy steps] per env per iteration."""
    minibatch_size: int = bounded(32768, 1, 1 << 24)
    """Samples per minibatch; must divide num_envs * num_steps_per_env."""
    num_learning_epochs: int = bounded(8, 1, 100)
    """Passes over the rollout per iteration."""
    learning_rate: float = bounded(1e-3, 1e-8, 1.0)
    """Initial Adam learning rate."""
    schedule: Schedule = Schedule.ADAPTIVE
    """Learning-rate schedule: adaptive (paper) or fixed."""
    desired_kl: float = bounded(0.016, 1e-6, 10.0)
    """KL threshold of the adaptive schedule."""
    lr_min: float = bounded(1e-6, 1e-10, 1.0)
    """Lower bound of the adaptive learning rate (rl_games 1e-6)."""
    lr_max: float = bounded(1e-2, 1e-10, 1.0)
    """Upper bound of the adaptive learning rate (rl_games 1e-2)."""
    gamma: float = bounded(0.99, 0.0, 1.0)
    """Discount per policy step."""
    lam: float = bounded(0.95, 0.0, 1.0)
    """GAE lambda."""
    clip_param: float = bounded(0.2, 0.0, 10.0)
    """PPO ratio clip and value clip."""
    value_loss_coef: float = bounded(2.0, 0.0, 100.0)
    """rl_games critic_coef; the loss uses 0.5 * coef * value error^2, as rl_games does."""
    clip_value_loss: bool = True
    """Clip the value update to +-clip_param around the rollout values (rl_games clip_value)."""
    entropy_coef: float = bounded(0.0, 0.0, 1.0)
    """Entropy bonus weight."""
    bounds_loss_coef: float = bounded(1e-4, 0.0, 1.0)
    """Weight of sum(relu(|mu| - bounds_soft)^2) (rl_games bounds loss)."""
    bounds_soft: float = bounded(1.1, 0.0, 10.0)
    """Soft bound on the action mean."""
    max_grad_norm: float = bounded(1.0, 1e-6, 1e6)
    """Global gradient-norm clip over all trainable parameters."""
    reward_scale: float = bounded(0.1, 1e-6, 1e6)
    """Rewards are multiplied by this for learning only (rl_games reward_shaper); logs stay unscaled."""
    normalize_value: bool = True
    """Critic predicts returns normalized by running mean/std of the returns (rl_games normalize_value)."""
    normalize_advantage: bool = True
    """Normalize advantages over the whole rollout."""
    bootstrap_time_outs: bool = False
    """Add gamma * V(s) to the reward of time-out steps. False as in the original: its time-out is
    penalized (timeout reward -10), i.e. treated as a failure, not as a cut."""

    RETIRED_FIELDS: ClassVar[dict[str, Retired]] = {
        "mirror_augment": Retired(False, "experiments/README.md, row `depth_union_sym`"),
        "mirror_loss_coef": Retired(0.0, "experiments/README.md, row mirror loss"),
    }

    def check(self, source: str, prefix: str) -> None:
        if self.lr_min > self.lr_max:
            raise ConfigError(f"{source}: {prefix}lr_min: {self.lr_min:g} is above lr_max {self.lr_max:g}")


class Backward(enum.Enum):
    """What the analytic learner's gradient flows through (benchmarks/gradients.py measures both)."""

    SIMULATOR = "simulator"
    """The real step, re-run eagerly in torch on the differentiable state: exact."""
    SURROGATE = "surrogate"
    """:mod:`dronerace.sim.surrogate`: thrust and body rates as first-order lags, no controller."""


@dataclass
class AnalyticWeights(Validated):
    """Weights of the analytic learner's loss terms (:mod:`dronerace.learn.analytic_loss`)."""

    progress: float = bounded(1.0, 0.0, 1e3)
    """Per m flown toward the target gate's pass region (the term is minus that distance)."""
    obstacle: float = bounded(2.0, 0.0, 1e3)
    """Barrier on the clearance to obstacles and gate bars."""
    ground: float = bounded(2.0, 0.0, 1e3)
    """Barrier on the height above the ground."""
    bounds: float = bounded(2.0, 0.0, 1e3)
    """Barrier on the distance to the world's bounds."""
    smooth: float = bounded(0.02, 0.0, 1e3)
    """Per squared stick change between policy steps."""
    action_bound: float = bounded(1.0, 0.0, 1e3)
    """Per squared stick excess of the action mean beyond [-1, 1]."""


@dataclass
class AnalyticCfg(Validated):
    """Analytic policy gradients through the simulator instead of PPO (off by default).

    The real simulator flies the policy's mean action; the gradient of a loss on the flown
    states (exact geometry, training only) reaches the policy through a differentiable surrogate
    of the drone (:mod:`dronerace.sim.surrogate`, straight-through). An iteration of
    ``ppo.num_steps_per_env`` policy steps is cut into windows of ``horizon`` steps with one
    optimizer step each; the state is detached between windows (:mod:`dronerace.learn.analytic`).
    With ``critic``, a learned value of the loss-to-go closes each window (:mod:`dronerace.learn.analytic_critic`).
    """

    enabled: bool = False
    """True: this learner; False: PPO."""
    backward: Backward = Backward.SIMULATOR
    """The gradient's path: the real simulator's own step, or the surrogate."""
    horizon: int = bounded(32, 1, 4096)
    """Policy steps per window (one backward pass and one Adam step); must divide ppo.num_steps_per_env."""
    gradient_decay: float = bounded(0.9, 0.0, 1.0)
    """Factor on the gradient per policy step back through the state (1: the exact straight-through
    gradient of the window; smaller: less variance from the far past)."""
    learning_rate: float = bounded(3e-4, 1e-8, 1.0)
    """Adam learning rate (fixed)."""
    safe: float = bounded(0.6, 1e-3, 10.0)
    """m, clearance at which the obstacle, ground and bounds barriers start (measured from the drone
    box's bounding sphere)."""
    gate_margin: float = bounded(0.3, 0.0, 5.0)
    """m, the pass region keeps this far from every bar of the target gate."""
    gate_lead: float = bounded(1.0, 0.0, 20.0)
    """m, the progress term aims this far beyond the gate's plane, along its normal."""
    weights: AnalyticWeights = field(default_factory=AnalyticWeights)
    """Loss term weights."""
    critic: bool = False
    """True: a learned value V(s) of the discounted loss-to-go closes every window (SHAC, Xu et al.
    2022; :mod:`dronerace.learn.analytic_critic`): the window's loss becomes
    ``sum_t gamma^t l_t + gamma^H V(x_H)`` (the gradient reaching V's input through the state, not its
    weights) and V is fitted on TD(lambda) targets after each policy step. False: the plain window
    mean of the step losses, as before (the preset's)."""
    gamma: float = bounded(0.99, 0.0, 1.0)
    """With critic: discount per policy step of the window loss and of the critic's targets (0.99: a
    half-life of 69 steps, 2.8 s at 25 Hz)."""
    lam: float = bounded(0.95, 0.0, 1.0)
    """With critic: TD(lambda) of the critic's targets (0: one-step targets c + gamma V(s'); 1: the
    window's discounted costs to its end, then V there)."""
    crash_cost: float = bounded(10.0, 0.0, 1e6)
    """With critic: loss units (the progress term's, m) added on a step that ends in a crash (collision
    or out of bounds); a constant, so it reaches the policy only through the critic's values (10: the
    env's collision reward for PPO, -10 against its progress weight 1 per m)."""
    critic_learning_rate: float = bounded(1e-3, 1e-8, 1.0)
    """With critic: Adam learning rate of the critic (fixed)."""
    critic_hidden_dims: tuple[int, ...] = bounded((128, 64), 1, 4096)
    """With critic: its trunk's layer widths (``policy.activation`` after each; inputs: the actor's
    observation groups)."""
    critic_epochs: int = bounded(4, 1, 100)
    """With critic: passes over a window's num_envs * horizon states per fit."""
    critic_minibatches: int = bounded(4, 1, 1 << 16)
    """With critic: Adam steps per pass (at most num_envs * horizon, the window's states)."""


@dataclass
class RunCfg(Validated):
    """The training loop."""

    iterations: int = bounded(1000, 1, 10_000_000)
    """PPO iterations (one rollout + one update each)."""
    save_interval: int = bounded(50, 1, 10_000_000)
    """Checkpoint every this many iterations (and at exit)."""
    keep_checkpoints: int = bounded(3, 1, 10_000)
    """Periodic checkpoints kept on disk (the newest)."""
    naive: bool = False
    """Ablation: draw the random tracks once and keep them for the whole run (no per-rollout randomize)."""
    respawn: bool = False
    """With ``naive``: still re-spawn every env on its fixed track before every rollout, as
    ``randomize()`` does, so that the tracks (with the camera mounts and dynamics drawn with them) are
    the only difference from the default run."""
    seed: int = bounded(0, 0, MAX_SEED)
    """Seed of the env, policy-noise, latent-noise and minibatch generators."""
    progress_bar: bool = True
    """Show a tqdm bar with the iteration ETA."""
    torch_threads: int = bounded(1, 0, 1024)
    """CPU threads of torch for this process (0 = torch's default, one per core). One by default: a
    second thread buys little on the env's small ops, and OpenMP threads spin-waiting beside another
    busy process collapse (docs/learning.md, *Threads beside a busy machine*); a second process
    (torchrun) uses a second core instead."""


@dataclass
class TrainCfg(Validated):
    """One training run."""

    env_preset: str = "paper"
    """Env preset (data/configs/env/<name>.yaml or a YAML path) that ``env`` starts from."""
    num_envs: int = bounded(512, 1, 1 << 20)
    """Parallel envs."""
    env: EnvCfg = field(default_factory=EnvCfg)
    """The env config (the env preset, then this preset's ``env:`` section, then ``env.*`` overrides)."""
    encoder: EncoderCfg = field(default_factory=EncoderCfg)
    """Frozen depth encoder."""
    policy: PolicyCfg = field(default_factory=PolicyCfg)
    """Actor-critic network."""
    ppo: PPOCfg = field(default_factory=PPOCfg)
    """PPO hyperparameters."""
    run: RunCfg = field(default_factory=RunCfg)
    """Training loop."""
    curriculum: CurriculumCfg = field(default_factory=CurriculumCfg)
    """Obstacle-density curriculum (off by default)."""
    analytic: AnalyticCfg = field(default_factory=AnalyticCfg)
    """Analytic policy gradients instead of PPO (off by default)."""

    RETIRED_FIELDS: ClassVar[dict[str, Retired]] = {
        "dagger": Retired({"teacher": "", "teacher_share": 0.5, "share_decay": 0.8, "share_min": 0.0625,
                           "learning_rate": 5e-4}, "experiments/README.md, row teacher → student"),
    }

    def check(self, source: str, prefix: str) -> None:
        samples = self.num_envs * self.ppo.num_steps_per_env
        if samples % self.ppo.minibatch_size:
            raise ConfigError(f"{source}: {prefix}ppo.minibatch_size: {self.ppo.minibatch_size} does not divide "
                              f"num_envs * ppo.num_steps_per_env = {samples}")
        if self.curriculum.enabled and self.run.naive:
            raise ConfigError(f"{source}: {prefix}curriculum.enabled: a naive run never draws new worlds; turn one "
                              "of them off")
        if self.run.respawn and not self.run.naive:
            raise ConfigError(f"{source}: {prefix}run.respawn: only for naive runs (the default run re-spawns "
                              "every env in randomize()); set run.naive=true or drop it")
        if self.analytic.enabled and self.ppo.num_steps_per_env % self.analytic.horizon:
            raise ConfigError(f"{source}: {prefix}analytic.horizon: {self.analytic.horizon} does not divide "
                              f"ppo.num_steps_per_env = {self.ppo.num_steps_per_env}")
        if self.analytic.critic and not self.analytic.enabled:
            raise ConfigError(f"{source}: {prefix}analytic.critic: only for the analytic learner; set "
                              "analytic.enabled=true or drop it")
        states = self.num_envs * self.analytic.horizon
        if self.analytic.critic and self.analytic.critic_minibatches > states:
            raise ConfigError(f"{source}: {prefix}analytic.critic_minibatches: {self.analytic.critic_minibatches} "
                              f"exceeds the window's states, num_envs * analytic.horizon = {states}")


def load_train_cfg(preset: str = "paper", overrides: list[str] | None = None) -> TrainCfg:
    """Defaults, the env preset, a train preset (shipped name or YAML path), then ``key.sub=value`` overrides.

    Raises:
        ConfigError: unknown preset, unknown field, out-of-range value or inconsistent settings.
    """
    data, source = load_train_preset(preset_path(preset))
    return train_cfg_from_dict(data, source, parse_overrides(list(overrides or [])))


MAX_BASE_DEPTH = 8
"""Most ``base:`` links one train preset may follow (its base, its base's base, ...)."""


def load_train_preset(path: str | Path) -> tuple[dict, str]:
    """A train preset file's mapping with its ``base:`` chain resolved, and the source naming it in errors.

    ``base: NAME`` names a train preset: ``NAME.yaml`` beside the file first, unless that is the file
    itself (a preset of the package names its siblings, and presets kept together elsewhere, such as
    experiments/configs/, keep their chains), else a shipped one; ``base: PATH.yaml`` names a file (a
    relative path is relative to the file that names it). The base's mapping (its own base resolved
    first) lies under the file's: mappings merge key by key, any other value (a number, a string, a
    list) is the file's.
    The result holds no ``base`` key; the source is the file's path, followed by its bases' if any.

    Raises:
        ConfigError: naming the file: a base that is not a string, an unknown preset or missing file,
            a cycle, or a chain of more than :data:`MAX_BASE_DEPTH` bases.
    """
    chain = [Path(path)]
    layers = [load_yaml(path)]
    while "base" in layers[-1]:
        child, base = chain[-1], layers[-1].pop("base")
        if not isinstance(base, str) or not base.strip():
            raise ConfigError(f"{child}: base: expected a train preset name or a YAML path, got {show(base)}")
        base_path = _base_path(base, child)
        names = " -> ".join(str(p) for p in [*chain, base_path])
        if any(base_path.resolve() == p.resolve() for p in chain):
            raise ConfigError(f"{child}: base: {show(base)} makes a cycle: {clip(names, 600)}")
        if len(chain) > MAX_BASE_DEPTH:
            raise ConfigError(f"{chain[0]}: base: a chain of more than {MAX_BASE_DEPTH} bases: {names}")
        chain.append(base_path)
        layers.append(load_yaml(base_path))
    data: dict = {}
    for layer in reversed(layers):
        data = _deep_merge(data, layer)
    bases = f" (bases: {', '.join(str(p) for p in chain[1:])})" if len(chain) > 1 else ""
    return data, f"{chain[0]}{bases}"


def _base_path(base: str, child: Path) -> Path:
    """The file that ``base: <base>`` in train preset ``child`` names."""
    if Path(base).suffix in (".yaml", ".yml"):
        path = Path(base) if Path(base).is_absolute() else child.parent / base
        if not path.is_file():
            raise ConfigError(f"{child}: base: {path}: file not found")
        return path
    sibling = child.parent / f"{base}.yaml"
    try:  # not the file itself: ``base: state`` in a state.yaml of one's own amends the shipped state
        beside = Path(base).name == base and sibling.is_file() and sibling.resolve() != child.resolve()
    except OSError:  # a name no file system holds (ENAMETOOLONG): no file beside it either
        beside = False
    if beside:
        return sibling
    try:
        return find_preset("train", base, "train preset")
    except ConfigError as exc:
        raise ConfigError(f"{child}: base: {exc}; nor is it a file beside this one") from None


def _deep_merge(under: dict, over: dict) -> dict:
    """``under`` with ``over`` on top: a mapping in both merges key by key, anything else is ``over``'s."""
    out = dict(under)
    for key, value in over.items():
        both = isinstance(value, dict) and isinstance(out.get(key), dict)
        out[key] = _deep_merge(out[key], value) if both else value
    return out


def per_rank_overrides(cfg: TrainCfg, name: str, ranks: int) -> list[str]:
    """The ``num_envs`` and ``ppo.minibatch_size`` overrides that split ``cfg`` (named ``name`` in the
    message) over ``ranks`` torchrun processes, so that an iteration collects and learns from the same
    samples as one process.

    Raises:
        ConfigError: either count does not divide by ``ranks``.
    """
    if cfg.num_envs % ranks or cfg.ppo.minibatch_size % ranks:
        raise ConfigError(f"{name}'s num_envs {cfg.num_envs} and ppo.minibatch_size {cfg.ppo.minibatch_size} "
                          "must both divide by it")
    return [f"num_envs={cfg.num_envs // ranks}", f"ppo.minibatch_size={cfg.ppo.minibatch_size // ranks}"]


def train_cfg_from_dict(data: dict, source: str, overrides: dict | None = None) -> TrainCfg:
    """Build and validate a TrainCfg from a preset mapping (``source`` names it in errors) and overrides."""
    overrides = overrides or {}
    if "base" in data:
        raise ConfigError(f"{source}: base: a base preset is resolved when a preset file is read "
                          "(load_train_cfg, load_train_preset); this mapping must be resolved already")
    env_preset = overrides.get("env_preset", data.get("env_preset", TrainCfg.env_preset))
    if not isinstance(env_preset, str):
        raise ConfigError(f"{source}: env_preset: expected a preset name, got {show(env_preset)}")
    return update_layers(TrainCfg(env=load_env_cfg(env_preset)), [(data, source), (overrides, "command line")])


def preset_names() -> list[str]:
    """Names of the shipped train presets."""
    return shipped_presets("train")


def preset_path(preset: str) -> Path:
    """The YAML file of a shipped train preset name, or ``preset`` itself when it is a YAML path."""
    path = find_preset("train", preset, "train config")
    if not path.is_file():
        raise ConfigError(f"{path}: train config file not found")
    return path


@dataclass
class PretrainCfg(Validated):
    """One depth-encoder pretraining run (``dronerace pretrain-encoder``)."""

    profile: str = "cpu"
    """Env preset (shipped name or YAML path) whose camera sets the resolution (``cpu``: 36x64,
    ``paper``: 270x480) and whose ``drone_box`` sets the inflation of the collision images."""
    num_images: int = bounded(20000, 1, 10_000_000)
    """Training pairs (the held-out pairs come on top)."""
    epochs: int = bounded(20, 1, 100_000)
    """Passes over the training pairs."""
    beta: float = bounded(3.0, 0.0, None)
    """KL weight (the Aerial Gym file name suggests 3)."""
    robot_radius: float | None = bounded(None, 0.0, 5.0)
    """m: inflation of the collision image; null = the bounding-sphere radius of the profile's
    ``drone_box`` (0.2178 m for the default box)."""
    batch_size: int = bounded(64, 1, 1 << 20)
    """Images per optimizer step."""
    learning_rate: float = bounded(3e-4, 1e-8, 1.0)
    """Adam learning rate."""
    holdout_fraction: float = bounded(0.1, 1e-6, 1.0)
    """Held-out pairs (from separate scenes) as a fraction of num_images."""
    scenes_per_batch: int = bounded(64, 1, 1 << 16)
    """Envs per generated world batch."""
    seed: int = bounded(0, 0, MAX_SEED)
    """Seeds the scene, pose, init and minibatch generators."""

    def check(self, source: str, prefix: str) -> None:
        try:
            env_preset_path(self.profile)
        except ConfigError as exc:
            raise ConfigError(f"{source}: {prefix}profile: {exc}") from None


def load_pretrain_cfg(preset: str | None = None, overrides: list[str] | None = None,
                      options: dict | None = None) -> PretrainCfg:
    """Defaults, then a pretrain preset (shipped name or YAML path; none: the defaults alone), then
    ``options`` (field -> value, e.g. from command-line flags), then ``key=value`` overrides.

    Raises:
        ConfigError: unknown preset, unknown field or out-of-range value (names file and field).
    """
    layers = [(dict(options or {}), "command line"), (parse_overrides(list(overrides or [])), "command line")]
    if preset is not None:
        path = find_preset("pretrain", preset, "pretrain config")
        layers.insert(0, (load_yaml(path), str(path)))
    return update_layers(PretrainCfg(), layers)
