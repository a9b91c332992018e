"""A console command run through its main() in the test process: its exit code and output as subprocess.run
gives them, without an interpreter start (a few seconds each on a busy 2-core machine)."""

from __future__ import annotations

import contextlib
import io
import subprocess
from collections.abc import Callable, Sequence


def run_main(main: Callable[[list[str]], int], args: Sequence[str], name: str) -> subprocess.CompletedProcess[str]:
    """``main(args)`` with stdout and stderr captured; an argparse exit (SystemExit) gives its code, as in a shell."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as end:
            code = end.code if isinstance(end.code, int) else (0 if end.code is None else 1)
    return subprocess.CompletedProcess([name, *args], code, out.getvalue(), err.getvalue())


def pacman_ctl(*args: str) -> subprocess.CompletedProcess[str]:
    """pacman-ctl ARGS through its main() in this process (its own rclpy context, beside a probe's)."""
    from pacman_ros.tools.ctl import main

    return run_main(main, args, "pacman-ctl")


def lifecycle(*args: str) -> subprocess.CompletedProcess[str]:
    """pacman-ctl lifecycle ARGS with a 10 s timeout per call."""
    return pacman_ctl("lifecycle", *args, "--timeout", "10")
