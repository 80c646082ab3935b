"""Batched quadrotor simulator: rigid body, rotors, drag and a Betaflight-style rate controller."""

from dronerace.sim.config import (
    Backend,
    BodyCfg,
    ControllerCfg,
    DragCfg,
    Integrator,
    RandomizationCfg,
    RotorCfg,
    RotorInit,
    SimCfg,
)
from dronerace.sim.controller import hover_throttle
from dronerace.sim.quadrotor import Quadrotor
from dronerace.sim.state import QuadParams, QuadState, StepTrace

__all__ = ["Backend", "BodyCfg", "ControllerCfg", "DragCfg", "Integrator", "QuadParams", "QuadState", "Quadrotor",
           "RandomizationCfg", "RotorCfg", "RotorInit", "SimCfg", "StepTrace", "hover_throttle"]
