"""A family plugin that cannot be used breaks only itself: one line naming its distribution and entry point
(exit code 2, no traceback) from a tool and from a node, and every other family still loads.

The broken plugins are a real distribution to importlib.metadata, a ``*.dist-info`` folder and a module on
the PYTHONPATH of a subprocess; nothing is installed, so no other test sees them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pacman_ros.tasks.registry import GROUP

DISTRIBUTION = "broken-families 0.1"
ENTRY_POINTS = {
    "broken_import": "no_such_module_of_broken_families:Family",
    "broken_type": "broken_families:not_a_family",
    "halfcheetah_vel": "broken_families:Clash",
    "broken_class": "broken_families:NotAFamily",
    "misnamed": "broken_families:misnamed",
    "broken_build": "broken_families:raises",
    "broken_contract": "broken_families:NoTrainingTasks",
}
MODULE = """
from pacman_ros.tasks.halfcheetah_vel import HalfCheetahVelFamily


def not_a_family():
    return {"name": "broken_type"}


class Clash(HalfCheetahVelFamily):
    pass


class NotAFamily:
    pass


def misnamed():
    return HalfCheetahVelFamily()


def raises():
    raise RuntimeError("cannot find my licence file\\nsecond line of the message")


class NoTrainingTasks(HalfCheetahVelFamily):
    name = "broken_contract"

    def __init__(self):
        super().__init__()
        self._train = []
"""
EXPECTED = {  # what each refusal says beside the distribution and the entry point
    "broken_import": "fails to import: ModuleNotFoundError: No module named 'no_such_module_of_broken_families'",
    "broken_type": "returned a dict: expected a TaskFamily",
    "halfcheetah_vel": "is registered 2 times: by entry point 'halfcheetah_vel = pacman_ros.tasks.halfcheetah_vel:",
    "broken_class": "names the class NotAFamily: expected a TaskFamily subclass",
    "misnamed": "its name is 'halfcheetah_vel': expected the entry point's name 'misnamed'",
    "broken_build": "cannot be built: RuntimeError: cannot find my licence file",
    "broken_contract": "breaks the TaskFamily contract (docs/tasks.md): it has no training tasks",
}


@pytest.fixture(scope="module")
def broken_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The environment of a subprocess that sees the broken distribution beside the installed ones."""
    root = tmp_path_factory.mktemp("broken_plugins")
    info = root / "broken_families-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-families\nVersion: 0.1\n")
    lines = [f"{name} = {value}" for name, value in ENTRY_POINTS.items()]
    (info / "entry_points.txt").write_text(f"[{GROUP}]\n" + "\n".join(lines) + "\n")
    (root / "broken_families.py").write_text(MODULE)
    path = os.pathsep.join(p for p in (str(root), os.environ.get("PYTHONPATH", "")) if p)
    return {**os.environ, "PYTHONPATH": path}


# One interpreter runs pacman-cluster's main on every case, as its console script does (sys.exit(main())), and
# asks the registry for every family: one import of the tool instead of one per case.
PROBE = """
import contextlib, io, json, sys
from pacman_ros.tasks.family import TaskFamily
from pacman_ros.tasks.registry import FamilyPluginError, family_names, get_family
from pacman_ros.tools.cluster import main

def cluster(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as end:
            code = end.code
    return {"code": code, "stdout": out.getvalue(), "stderr": err.getvalue()}

families = {}
for name in family_names():
    try:
        families[name] = "ok" if isinstance(get_family(name), TaskFamily) else "not a family"
    except FamilyPluginError as err:
        families[name] = str(err)
runs = {name: cluster("--family", name, "--k", "2") for name in sys.argv[1:]}
runs["halfcheetah_fwdback"] = cluster("--family", "halfcheetah_fwdback", "--k", "2", "--json")
print(json.dumps({"families": families, "runs": runs}))
"""
CLI_CASES = ["broken_import", "broken_type", "halfcheetah_vel"]  # the three: no import, wrong type, name taken


@pytest.fixture(scope="module")
def probed(broken_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", PROBE, *CLI_CASES],
        cwd=tmp_path_factory.mktemp("cwd"),
        env=broken_env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def one_line_refusal(output: str, name: str) -> None:
    """The refusal is one line, naming the distribution and the entry point, and says what is wrong."""
    assert "Traceback" not in output, output
    line = output.strip()
    assert len(line.splitlines()) == 1, output
    assert f"distribution '{DISTRIBUTION}'" in line and f"'{name} = {ENTRY_POINTS[name]}'" in line, line
    assert EXPECTED[name] in line, line


@pytest.mark.parametrize("name", CLI_CASES)
def test_a_tool_refuses_a_broken_plugin_in_one_line(name: str, probed: dict) -> None:
    run = probed["runs"][name]
    assert run["code"] == 2 and not run["stdout"], run
    assert run["stderr"].startswith("pacman-cluster: error: task family"), run
    one_line_refusal(run["stderr"], name)


@pytest.mark.parametrize("name", sorted(ENTRY_POINTS))
def test_the_registry_refuses_each_broken_plugin_in_one_line(name: str, probed: dict) -> None:
    one_line_refusal(probed["families"][name], name)


def test_every_other_family_still_works(probed: dict) -> None:
    others = {name: v for name, v in probed["families"].items() if name not in ENTRY_POINTS}
    assert {"halfcheetah_fwdback", "humanoid_dir", "metaworld_mt50"} <= set(others)
    assert all(v == "ok" for v in others.values()), others  # the built-ins, and any plugin installed in the venv
    run = probed["runs"]["halfcheetah_fwdback"]
    assert run["code"] == 0, run
    assert json.loads(run["stdout"])["coverage"] == 1.0


def test_a_node_refuses_to_start_on_a_broken_plugin(broken_env: dict[str, str], tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "sim_bridge.node", "--ros-args", "-p", "family:=broken_type"],
        cwd=tmp_path,
        env=broken_env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    output = done.stdout + done.stderr
    assert done.returncode == 2, output
    assert "Traceback" not in output, output
    line = next(line for line in output.splitlines() if "cannot start" in line)
    assert f"distribution '{DISTRIBUTION}'" in line and EXPECTED["broken_type"] in line, output
