"""Committee members at run time: the checkpoint format and the torch-free inference ``Policy`` (ground).

Policy nodes and evaluation load members through here; only training (pacman_ros.rl) needs torch.
"""
