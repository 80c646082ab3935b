"""The racing environment (the paper POMDP) and its API adapters."""

from dronerace.env.config import STRESS_INIT, EnvCfg, InitCfg, Mode, ObsCfg, RewardCfg, RewardWeights, load_env_cfg
from dronerace.env.racing_env import RacingEnv
from dronerace.env.state import EnvState
from dronerace.env.step_info import StepInfo
from dronerace.env.terminations import Termination

__all__ = ["STRESS_INIT", "EnvCfg", "EnvState", "InitCfg", "Mode", "ObsCfg", "RacingEnv", "RewardCfg",
           "RewardWeights", "StepInfo", "Termination", "load_env_cfg"]
