"""The racing environment (the paper POMDP) and its API adapters."""
