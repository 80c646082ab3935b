# The paper's training setup (original train_rand_dr.sh): 480 x 270 depth, 4 trees + 12 walls,
# 150-step episodes. These are the EnvCfg defaults, so nothing differs.
{}
