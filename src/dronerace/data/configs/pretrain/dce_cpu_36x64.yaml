# The recipe of the shipped encoder dce_cpu_36x64 (docs/encoder/dce_cpu_36x64.json):
#   dronerace pretrain-encoder --config dce_cpu_36x64
# Only what differs from the PretrainCfg defaults (src/dronerace/learn/config.py).
profile: cpu
epochs: 15
robot_radius: 0.22   # the rounded radius it was trained with (the drone box's own is 0.2178 m)
