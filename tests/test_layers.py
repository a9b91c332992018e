"""The layers of docs/architecture.md, checked: the ground imports neither rclpy nor torch, training never
reaches rclpy, and the nodes never import training code. Each check runs in a fresh interpreter, since
this test process has imported everything already."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
GROUND = ("tasks", "committee", "sim", "policy", "robot")
# Which folder may import which (docs/architecture.md): each layer only from itself and the ones below it.
MAY_IMPORT = {
    "tasks": {"tasks"},
    "committee": {"tasks", "committee"},
    "sim": {"tasks", "sim"},
    "robot": {"robot"},
    "policy": {"tasks", "committee", "policy"},
    "rl": {*GROUND, "rl"},
    "experiments": {*GROUND, "rl", "experiments"},
    "nodes": {*GROUND, "nodes"},
    "sim_bridge": {*GROUND, "nodes", "sim_bridge"},
    # What tests/ and bench/ both drive: anything of the package, never tests/ or bench/ (neither is installed).
    "harness": {*GROUND, "rl", "experiments", "nodes", "sim_bridge", "tools", "harness"},
}
TOP_LEVEL = ("sim_bridge", "harness")  # layers that are folders of the repository's root, not of pacman_ros/
NOT_INSTALLED = ("harness", "tests", "bench")  # no layer of the package may import these


def modules(package: str) -> list[str]:
    """Every module of a package directory under pacman_ros/ (or the top-level sim_bridge/), as import names."""
    root = REPO / "pacman_ros" / package if package != "sim_bridge" else REPO / "sim_bridge"
    names = []
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(REPO).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def loaded_after_import(names: list[str]) -> set[str]:
    """Every module loaded in a fresh interpreter after importing ``names``."""
    code = (
        "import importlib, json, sys\n"
        f"for name in {names!r}:\n    importlib.import_module(name)\n"
        "print(json.dumps(sorted(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.splitlines()[-1]))


def top_level(modules_loaded: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules_loaded}


@pytest.mark.parametrize("package", GROUND)
def test_the_ground_loads_neither_rclpy_nor_torch(package: str) -> None:
    names = modules(package)
    assert names, f"pacman_ros/{package} has modules"
    loaded = top_level(loaded_after_import(names))
    assert not loaded & {"rclpy", "torch", "pacman_msgs"}, f"pacman_ros.{package} loaded {loaded & {'rclpy', 'torch'}}"


@pytest.mark.parametrize("package", ["rl", "experiments"])
def test_training_loads_torch_but_never_rclpy(package: str) -> None:
    loaded = top_level(loaded_after_import(modules(package)))
    assert "torch" in loaded and "rclpy" not in loaded and "pacman_msgs" not in loaded


@pytest.mark.parametrize("package", ["nodes", "sim_bridge"])
def test_the_nodes_never_import_training_code_or_torch(package: str) -> None:
    loaded = loaded_after_import(modules(package))
    assert "rclpy" in loaded
    training = ("pacman_ros.rl", "pacman_ros.experiments", "torch.")
    assert not [m for m in loaded if m == "torch" or m.startswith(training)]


def imported_layers(path: Path) -> set[str]:
    """The pacman_ros packages (and sim_bridge, harness, tests, bench) a file imports, at any depth of the file
    (lazy imports too)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        for name in names:
            parts = name.split(".")
            if parts[0] == "pacman_ros" and len(parts) > 1:
                found.add(parts[1])
            elif parts[0] in ("sim_bridge", *NOT_INSTALLED):
                found.add(parts[0])
    return found


@pytest.mark.parametrize("layer", sorted(MAY_IMPORT))
def test_each_layer_imports_only_the_layers_it_may(layer: str) -> None:
    root = REPO / layer if layer in TOP_LEVEL else REPO / "pacman_ros" / layer
    wrong = {str(p.relative_to(REPO)): sorted(imported_layers(p) - MAY_IMPORT[layer]) for p in root.rglob("*.py")}
    assert not {f: w for f, w in wrong.items() if w}, f"{layer} may import only {sorted(MAY_IMPORT[layer])}"
