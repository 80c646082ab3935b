"""Batched quadrotor simulator: rigid body, rotors, drag and a Betaflight-style rate controller."""
