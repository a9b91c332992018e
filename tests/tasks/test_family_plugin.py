"""A task family of one's own, from nothing to a running graph: the commands docs/tasks.md shows, run as it
shows them on the example plugin examples/reacher_target (its own distribution; nothing in pacman_ros names it).

Each command runs as the page writes it, with a tiny budget appended (argparse keeps the last value of an
option) and in a scratch copy of the example's folder, so the checkout stays clean and runs beside this
one do not meet. ``pip install -e`` installs the example into this venv once and leaves it there, as for a
user (``pip uninstall pacman-reacher-target`` removes it); test runs share the venv, so it installs under a
lock and only when the example is not installed from this checkout already (harness/examples.py).
"""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.examples import install_example
from harness.graph import REPO, Graph, Probe, wait_until
from pacman_msgs.msg import EpisodeResult
from pacman_ros.nodes.wire import stamp_seconds
from tests.tasks.test_family_sizes import assert_declared_sizes

PAGE = REPO / "docs" / "tasks.md"
SECTION = "### From nothing to a running graph"
EXAMPLE = REPO / "examples" / "reacher_target"
BIN = Path(sys.executable).parent
TINY = {  # appended to the page's commands: seconds of training, one episode per evaluation
    "pacman-cluster": ["--json"],
    "pacman-train": [
        *("--steps", "300", "--learning-starts", "100", "--batch-size", "32", "--hidden", "32,32"),
        *("--threads", "1", "--no-progress", "--json"),
    ],
    "pacman-eval": ["--episodes", "1", "--no-progress", "--json"],
    "pacman-ctl": ["--timeout", "60"],
}


def walkthrough() -> list[list[str]]:
    """The commands of the page's walkthrough, one argv each (comments dropped)."""
    text = PAGE.read_text()
    block = text[text.index(SECTION) :].split("```bash\n", 1)[1].split("```", 1)[0]
    return [argv for line in block.splitlines() if (argv := shlex.split(line, comments=True))]


def command(program: str) -> list[str]:
    """The page's one command of ``program`` (``pip``, ``cd``, ``pacman-train``, ...)."""
    found = [argv for argv in walkthrough() if argv[0] == program]
    assert len(found) == 1, f"{PAGE} shows {len(found)} {program} commands: {found}"
    return found[0]


def run(argv: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """One of the page's pacman commands, from the venv, with its tiny budget appended."""
    done = subprocess.run(
        [str(BIN / argv[0]), *argv[1:], *TINY.get(argv[0], [])],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, f"{shlex.join(argv)}: exit {done.returncode}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def installed() -> None:
    """The page's ``pip install -e examples/reacher_target``, offline, once per venv."""
    argv = command("pip")
    assert argv[:3] == ["pip", "install", "-e"], argv
    source = REPO / argv[3]
    assert source == EXAMPLE
    install_example(source)


@pytest.fixture(scope="module")
def folder(installed: None, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The page's ``cd examples/reacher_target``: a scratch copy of the folder (what the commands there write
    stays out of the checkout)."""
    assert REPO / command("cd")[1] == EXAMPLE
    copy = tmp_path_factory.mktemp("plugin") / EXAMPLE.name
    shutil.copytree(EXAMPLE, copy, ignore=shutil.ignore_patterns("*.egg-info", "build", "__pycache__", "committee"))
    return copy


@pytest.fixture(scope="module")
def trained(folder: Path) -> dict:
    """The page's pacman-train, on a tiny budget: its JSON summary."""
    return json.loads(run(command("pacman-train"), folder).stdout)


def test_the_page_walks_from_install_to_a_running_graph() -> None:
    programs = [argv[0] for argv in walkthrough()]
    assert programs == [
        "source",
        "pip",
        "cd",
        "pacman-cluster",
        "pacman-train",
        "pacman-eval",
        "pacman-launch",
        "pacman-ctl",
    ]
    assert command("source") == ["source", ".venv/bin/activate"]  # the test runs the venv's commands directly


def test_the_registry_resolves_the_plugins_descriptors(installed: None, tmp_path: Path) -> None:
    """As the selector and the sim do: by name from the registry, ids and labels, refusals with the reason."""
    code = """
import json
from pacman_ros.tasks.family import DescriptorError
from pacman_ros.tasks.registry import get_family
family = get_family("reacher_target")
first = family.tasks("train")[0]
out = {"known": family.resolve(task_id="target_00").task_id, "label": family.resolve("mine", [0.1, -0.1]).task_id,
       "new": family.resolve(params=[0.1, -0.1]).task_id, "again": family.resolve("target_00", first.params).task_id}
for key, kw in {"wrong": {"task_id": "target_00", "params": [0.1, 0.1]}, "far": {"params": [0.3, 0.0]}}.items():
    try:
        family.resolve(**kw)
    except DescriptorError as err:
        out[key] = str(err)
print(json.dumps(out))
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert (out["known"], out["label"], out["new"], out["again"]) == (
        "target_00",
        "mine",
        "target_+0.100_-0.100",
        "target_00",
    )
    assert "expected an id and params that agree" in out["wrong"] and "must lie in [-0.2, 0.2]" in out["far"]


def test_the_plugins_declared_sizes_are_its_environments(installed: None) -> None:
    from pacman_ros.tasks import registry

    assert_declared_sizes(registry.get_family("reacher_target"))


def test_cluster_covers_the_plugins_tasks(folder: Path) -> None:
    summary = json.loads(run(command("pacman-cluster"), folder).stdout)
    assert summary["family"] == "reacher_target" and summary["k"] == 2 and summary["coverage"] == 1.0
    epsilon = float(command("pacman-train")[command("pacman-train").index("--epsilon") + 1])
    assert summary["epsilon"] <= epsilon  # the page trains at an epsilon that covers every training task


def test_train_writes_a_committee_of_the_plugin_family(trained: dict, folder: Path) -> None:
    assert trained["family"] == "reacher_target" and trained["k"] == 2 and trained["coverage"] == 1.0
    for member in trained["members"]:
        assert (folder / "committee" / member["checkpoint"]).is_file()


def test_eval_scores_every_held_out_task(trained: dict, folder: Path) -> None:
    doc = json.loads(run(command("pacman-eval"), folder).stdout)
    assert doc["summary"]["tasks"] == 20 and {t["split"] for t in doc["tasks"]} == {"test"}
    assert all(len(t["member_returns"]) == 2 for t in doc["tasks"])


def test_launch_serves_the_plugin_family_and_takes_a_new_target(trained: dict, folder: Path, probe: Probe) -> None:
    argv = command("pacman-launch")
    assert argv[1:] == ["reacher_target.yaml"]
    started, selections = time.time(), len(probe.selections)
    # Graph runs the launcher from the repository root; env -C runs it in the folder, as the page does.
    graph = Graph(folder / argv[1], wrap=("env", "-C", str(folder)))
    try:

        def episode_of(task_id: str) -> EpisodeResult | None:
            return next(
                (e for e in probe.episodes if e.task_id == task_id and stamp_seconds(e.header.stamp) >= started), None
            )

        first = wait_until(lambda: episode_of("target_00"), 90, f"an episode of target_00\n{graph.output()}")
        assert first.length == 50 and first.member in (0, 1)
        ctl = run(command("pacman-ctl"), folder)
        target = [float(x) for x in command("pacman-ctl")[command("pacman-ctl").index("--params") + 1 :]]
        selection = wait_until(
            lambda: next((s for s in probe.selections[selections:] if list(s.parameters) == target), None),
            60,
            f"the selection of {target}\n{ctl.stdout}",
        )
        assert selection.covered and selection.task_id == "target_+0.100_-0.100"
        wait_until(lambda: episode_of(selection.task_id), 90, f"an episode of {selection.task_id}\n{graph.output()}")
        assert graph.stop() == 0, graph.output()
    finally:
        graph.kill()
