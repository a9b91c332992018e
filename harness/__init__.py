"""What the tests and the benchmarks both drive, in one place both may import (neither imports the other).

``graph``: a launched graph and a probe node; ``tiny_committee``: a random-init HalfCheetahVel committee;
``domain``: a ROS_DOMAIN_ID of a run's own; ``echo_node``: a separate-process echo of every pacman_msgs
message; ``standin_robot``: MuJoCo HalfCheetah behind a ros2_control robot's standard messages; ``examples``:
an example plugin of examples/ installed into the venv (offline, under a lock, once); ``hosts``, ``network_faults``
and ``net_probe``: two test hosts in network namespaces, the faults between them, and a recorder run inside one.
Not part of the installed package (pyproject.toml installs pacman_ros and sim_bridge only): it sits on top of
every layer, and nothing under pacman_ros/ or sim_bridge/ imports it (tests/test_layers.py).
"""
