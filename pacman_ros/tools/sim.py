"""pacman-sim: the MuJoCo simulation node (sim_bridge/node.py), behind its extra's check (extras.py).

A robot's base install has no MuJoCo. There, the command names the extra to install (exit 2) instead of
failing with an ImportError; sim_bridge may not import tools (tests/test_layers.py), so the check lives here.
"""

from sim_bridge.node import main

__all__ = ["main"]
