"""dronerace: obstacle-aware drone racing with one generalizable neural policy, on any CPU or GPU."""

__version__ = "0.1.0"
