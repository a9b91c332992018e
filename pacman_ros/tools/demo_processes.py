"""pacman-demo's child processes: pacman-launch and pacman-record, each a process group with its output in a log."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path


class ToolProcess:
    """A child process group (pacman-launch, pacman-record), its output kept in a log file."""

    def __init__(self, args: list[str], log_path: Path) -> None:
        self.log_path = log_path
        self.log = open(log_path, "w")
        self.process = subprocess.Popen(
            [sys.executable, "-m", *args], stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True
        )

    def alive(self) -> bool:
        return self.process.poll() is None

    def wait_line(self, text: str, timeout_s: float) -> bool:
        """Until ``text`` appears in its output (False if it exits or the time runs out first)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and self.alive():
            if text in self.log_path.read_text():
                return True
            time.sleep(0.05)
        return False

    def stop(self, timeout_s: float = 30.0) -> int:
        """Ctrl-C (pacman-launch stops every node, pacman-record closes its file); 0 only on a clean exit."""
        if self.alive():
            self.process.send_signal(signal.SIGINT)
        try:
            code = self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            code = self.process.wait()
        self.log.close()
        return code
