"""The one way every pacman node process starts and stops, so the launcher can rely on exit codes.

Exit codes: 0 after a clean shutdown (SIGINT / SIGTERM), 2 when the node cannot start with its
parameters or files (``ConfigurationError``: restarting would not help, so pacman-launch does not),
1 for anything else (a crash: pacman-launch restarts the node).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Callable
from typing import Protocol

import rclpy
import rclpy.logging
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.utilities import remove_ros_args

from pacman_ros.nodes.ros_defaults import apply_ros_defaults

EXIT_OK, EXIT_FAILURE, EXIT_CONFIGURATION = 0, 1, 2


class ConfigurationError(Exception):
    """Parameters or files a node cannot start with; the message says which and what was expected."""


class RunnableNode(Protocol):
    def run(self) -> bool:
        """Serve until shutdown; False if the node stopped because something failed."""

    def close(self) -> None:
        """Release threads and ROS entities."""

    def destroy_node(self) -> None: ...


def spin_until_shutdown(executor: Executor, poll_s: float = 0.1) -> None:
    """``executor.spin()`` that surely returns once its context is shut down (SIGINT, SIGTERM).

    rclpy's signal handler wakes the executors' waits before it shuts the context down. An executor that wakes
    in between sees the context still ok and waits again, with no timeout, for good: the node ignores the
    signal until the launcher's SIGKILL (seen in 2 of 41 runs of tests/test_msgs_dds.py; a second signal
    ended it). A watcher thread wakes the executor once more after the shutdown; the spin loop adds nothing.
    """
    spun_out = threading.Event()

    def watch() -> None:
        while not spun_out.wait(poll_s):
            if not executor.context.ok():
                executor.wake()
                return

    watcher = threading.Thread(target=watch, name="shutdown-watch", daemon=True)
    watcher.start()
    try:
        executor.spin()
    except ExternalShutdownException:
        pass
    finally:
        spun_out.set()
        watcher.join()


def run_node(
    factory: Callable[..., RunnableNode],
    argv: list[str] | None,
    prog: str,
    description: str,
    arguments: Callable[[argparse.ArgumentParser], None] | None = None,
) -> int:
    """Parse the (non-ROS) command line, init rclpy, build the node with ``factory``, serve, shut down.
    ``arguments`` adds a command's own options to the parser; ``factory`` gets their values as keywords."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(
        prog=prog,
        description=description,
        epilog="Parameters come as ROS arguments, e.g. --ros-args --params-file params/halfcheetah_vel.yaml "
        "(or -p name:=value); see docs/graph.md.",
    )
    if arguments is not None:
        arguments(parser)
    options = vars(parser.parse_args(remove_ros_args([prog, *argv])[1:]))
    apply_ros_defaults()
    # SIGINT must not raise KeyboardInterrupt: raised inside a Python call made from rclpy's C++ (a message
    # conversion in take_message, say) it corrupts that call. rclpy's own handler, installed by init and
    # chained to this one, shuts the context down and wakes every wait; the nodes' loops then end. This
    # handler only notes a Ctrl-C that comes before init.
    interrupted: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, frame: interrupted.append(signum))
    rclpy.init(args=[prog, *argv])
    node: RunnableNode | None = None
    try:
        if interrupted:
            return EXIT_OK
        node = factory(**options)
        return EXIT_OK if node.run() else EXIT_FAILURE
    except ConfigurationError as err:
        rclpy.logging.get_logger(prog).fatal(f"cannot start: {err}")
        return EXIT_CONFIGURATION
    except ExternalShutdownException:
        return EXIT_OK
    except Exception:
        if not rclpy.ok():  # a call cut short by the shutdown (a signal during start-up): that is the shutdown
            return EXIT_OK
        raise
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
