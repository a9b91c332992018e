"""A node that pacman-launch started dies with it, whatever killed the launcher (SIGKILL included).

The launcher puts its pid in the environment; a node whose parent is that pid asks the kernel for a
parent-death signal (Linux prctl PR_SET_PDEATHSIG): SIGTERM, which rclpy turns into a clean shutdown.
Without it, a launcher killed by the OOM killer or a closed terminal leaves its nodes running on the
DDS domain, and the next launch runs two sims and two selectors on the same topics. A node started
by hand (no launcher, or a parent that is not the launcher) is left as it is.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
from collections.abc import Mapping

LAUNCHER_PID_VAR = "PACMAN_LAUNCHER_PID"
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def exit_with_launcher(environ: Mapping[str, str] = os.environ) -> bool:
    """Arm SIGTERM-on-parent-death if the launcher named in the environment is this process's parent;
    True if armed."""
    try:
        launcher = int(environ.get(LAUNCHER_PID_VAR, ""))
    except ValueError:
        return False
    if not sys.platform.startswith("linux") or os.getppid() != launcher:
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != launcher:  # the launcher died before the request took effect: do what it would
        os.kill(os.getpid(), signal.SIGTERM)
    return True
