"""The console commands. Importing one that needs an install extra checks for it first (extras.py)."""

from pacman_ros.tools.extras import install

install()
