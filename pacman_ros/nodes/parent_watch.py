"""A node that pacman-launch started dies with it, whatever killed the launcher (SIGKILL included).

The launcher puts its pid in the environment and starts every node through this module
(``python -m pacman_ros.nodes.parent_watch MODULE ARG...``), which asks the kernel for a parent-death
signal (Linux prctl PR_SET_PDEATHSIG) before the node's own imports (rclpy, numpy: seconds under
load), then runs MODULE as ``python -m`` would. The signal is SIGTERM: the default action while the
node still imports, a clean shutdown once rclpy has installed its handlers. Without it, a launcher
killed by the OOM killer or a closed terminal leaves its nodes running on the DDS domain, and the
next launch runs two sims and two selectors on the same topics. A node whose parent is no longer the
launcher named in its environment was re-parented: the launcher died before the request took effect.
A node started by hand (no launcher pid in its environment) is left as it is.
"""

from __future__ import annotations

import ctypes
import os
import runpy
import signal
import sys
from collections.abc import Mapping

LAUNCHER_PID_VAR = "PACMAN_LAUNCHER_PID"
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def exit_with_launcher(environ: Mapping[str, str] = os.environ) -> bool:
    """Arm SIGTERM-on-parent-death if a launcher is named in the environment; True if armed. SIGTERM at
    once if that launcher is already gone (this process was re-parented)."""
    try:
        launcher = int(environ.get(LAUNCHER_PID_VAR, ""))
    except ValueError:
        return False
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != launcher:  # the launcher died before the request took effect: do what it would
        os.kill(os.getpid(), signal.SIGTERM)
    return True


def main() -> None:
    """``python -m pacman_ros.nodes.parent_watch MODULE ARG...``: arm, then run MODULE with ARG... as its argv."""
    if len(sys.argv) < 2:
        sys.exit("usage: python -m pacman_ros.nodes.parent_watch MODULE [ARG...]")
    module, *args = sys.argv[1:]
    exit_with_launcher()
    sys.argv = [module, *args]  # run_module replaces argv[0] with the module's file, as python -m does
    runpy.run_module(module, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
