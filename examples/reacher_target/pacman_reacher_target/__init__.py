"""An example task family plugin for pacman-ros: Gymnasium's Reacher with the target position as the task.

``family.py`` is the family (the tasks and their parameters, no simulator import: the selector loads it
without MuJoCo), ``env.py`` its environment (a ``pacman_ros.sim.env.TaskEnv``). The entry point in
pyproject.toml registers the family; nothing in pacman-ros names it.
"""
