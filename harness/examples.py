"""An example plugin of examples/ (its own distribution) installed into this venv as a user installs it.

``install_example(path)`` runs ``pip install -e <path>`` offline (no index, no build isolation, no
dependencies: the venv has them), under a lock in the venv that every run sharing the venv takes, and only when
the example is not installed from ``path`` already. It stays installed, as for a user (``pip uninstall
<distribution>`` removes it). The calling process can import the example's packages afterwards, also when the
install happened after it started (its ``.pth`` files are read then), and its task family resolves through this
process's registry (whose cached entry points are dropped).
"""

from __future__ import annotations

import fcntl
import importlib
import importlib.metadata
import importlib.util
import json
import site
import subprocess
import sys
import sysconfig
import tomllib
from pathlib import Path

from pacman_ros.tasks import registry

INSTALL_LOCK = Path(sys.prefix) / ".pacman-example-plugin.lock"
"""Taken while an example is checked and installed: runs sharing the venv install one at a time."""
OFFLINE_INSTALL = ["-q", "--no-deps", "--no-build-isolation", "--no-index", "--disable-pip-version-check"]


def installed_from(distribution: str) -> str:
    """Where this venv's copy of ``distribution`` was installed from (a file URL; "" when it is not installed)."""
    importlib.invalidate_caches()
    try:
        direct_url = importlib.metadata.distribution(distribution).read_text("direct_url.json") or "{}"
    except importlib.metadata.PackageNotFoundError:
        return ""
    return str(json.loads(direct_url).get("url", ""))


def install_example(path: Path) -> None:
    """``pip install -e path`` (offline, once per venv, under ``INSTALL_LOCK``) unless this venv has the example
    installed from ``path`` already; then its packages (``[tool.setuptools] packages``) import in this process."""
    path = Path(path).resolve()
    project = tomllib.loads((path / "pyproject.toml").read_text())
    distribution = project["project"]["name"]
    INSTALL_LOCK.parent.mkdir(parents=True, exist_ok=True)
    with open(INSTALL_LOCK, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another run installing an example waits here
        if installed_from(distribution) != path.as_uri():
            subprocess.run(
                [sys.executable, "-m", "pip", "install", *OFFLINE_INSTALL, "-e", str(path)],
                check=True,
                capture_output=True,
                timeout=300,
            )
        found = installed_from(distribution)
        if found != path.as_uri():
            raise RuntimeError(f"{distribution} is installed from {found or 'nowhere'}, not from {path.as_uri()}")
    importlib.invalidate_caches()
    packages = project.get("tool", {}).get("setuptools", {}).get("packages", [])
    if any(importlib.util.find_spec(name) is None for name in packages):  # installed since this process started
        site.addsitedir(sysconfig.get_paths()["purelib"])
    registry._entry_points.cache_clear()  # entry points read before the install
    registry.get_family.cache_clear()
