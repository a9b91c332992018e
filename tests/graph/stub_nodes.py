"""Stand-in node processes for the launcher's own tests (no ROS): how each behaves is in its node name.

python -m tests.graph.stub_nodes --ros-args -r __node:=NAME ...
  calm_*      run until SIGINT, then exit 0
  stubborn_*  ignore SIGINT and SIGTERM (the launcher must SIGKILL it)
  crash_*     exit 1 at once
  misconfig_* exit 2 at once (a configuration error)
"""

from __future__ import annotations

import signal
import sys
import time


def main() -> int:
    name = next(a.split(":=", 1)[1] for a in sys.argv if a.startswith("__node:="))
    print(f"{name} up", flush=True)
    if name.startswith("crash"):
        return 1
    if name.startswith("misconfig"):
        return 2
    if name.startswith("stubborn"):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        while True:
            time.sleep(0.05)
    except KeyboardInterrupt:
        print(f"{name} stopping", flush=True)
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
