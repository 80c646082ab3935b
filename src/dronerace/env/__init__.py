"""The racing environment (the paper POMDP) and its API adapters."""

from dronerace.env.config import STRESS_INIT, EnvCfg, InitCfg, Mode, ObsCfg, RewardCfg, RewardWeights, load_env_cfg
from dronerace.env.racing_env import RacingEnv

__all__ = ["STRESS_INIT", "EnvCfg", "InitCfg", "Mode", "ObsCfg", "RacingEnv", "RewardCfg", "RewardWeights",
           "load_env_cfg"]
