"""Checkpoint paths: a running pacman-policy loads only from ``allowed_checkpoint_dirs``.

One real policy node (its own process, real DDS); the test sets its ``checkpoint`` parameter over the
parameter service the way ``ros2 param set`` does. Every file offered is a valid checkpoint of the right
family and shape, so a refusal can only come from where it lies. Paths are resolved before the check:
a symlink or ``..`` out of an allowed directory is refused, a link into one is fine, and the start-up
checkpoint obeys the same rule.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.graph import REPO, Probe, wait_until
from harness.tiny_committee import member_checkpoint


def policy_command(committee: Path, *parameters: str) -> list[str]:
    args = [
        sys.executable,
        "-m",
        "pacman_ros.nodes.policy",
        "--ros-args",
        "-r",
        "__node:=pacman_policy_0",
        "-p",
        f"committee:={committee}",
        "-p",
        "member:=0",
    ]
    for parameter in parameters:
        args += ["-p", parameter]
    return args


@pytest.fixture(scope="module")
def places(committee: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A good checkpoint inside the committee, one in an extra allowed directory, one outside both, and links."""
    root = tmp_path_factory.mktemp("paths")
    extra, outside = root / "extra_allowed", root / "outside"
    good = member_checkpoint(committee / "updates" / "good.safetensors", seed=7)
    member_checkpoint(extra / "extra.safetensors", seed=8)
    stray = member_checkpoint(outside / "stray.safetensors", seed=9)
    (committee / "updates" / "link_out.safetensors").symlink_to(stray)
    (outside / "link_in.safetensors").symlink_to(good)
    (committee / "updates" / "dir_link").symlink_to(outside, target_is_directory=True)
    climb = os.path.relpath(stray, committee)  # ../..../outside/stray.safetensors
    return {
        "committee": committee,
        "extra": extra,
        "outside": outside,
        "good": good,
        "stray": stray,
        "climb": Path(climb),
    }


@pytest.fixture(scope="module")
def policy(places: dict[str, Path], probe: Probe) -> Iterator[subprocess.Popen[str]]:
    process = subprocess.Popen(
        policy_command(places["committee"], f"allowed_checkpoint_dirs:=['{places['committee']}', '{places['extra']}']"),
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        probe.parameter_client("pacman_policy_0", timeout_s=60)
        yield process
    finally:
        probe.close()  # before the node goes (Probe.close)
        os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=10)
        shutil.rmtree(places["committee"] / "updates", ignore_errors=True)


def sha_in_status(probe: Probe) -> str:
    mark = len(probe.statuses)
    return wait_until(lambda: probe.status("pacman_policy_0", after=mark), 20, "a policy status")["sha256"]


@pytest.mark.parametrize(
    "offered, why",
    [
        ("{outside}/stray.safetensors", "a file outside every allowed directory"),
        ("{committee}/updates/link_out.safetensors", "a symlink inside that points outside"),
        ("{committee}/updates/dir_link/stray.safetensors", "a symlinked directory inside that leads outside"),
        ("{committee}/{climb}", "'..' out of the committee directory"),
        ("{climb}", "a relative path (taken relative to the committee) that climbs out"),
    ],
)
def test_a_checkpoint_outside_the_allowed_directories_is_refused(
    policy: subprocess.Popen[str], probe: Probe, places: dict[str, Path], offered: str, why: str
) -> None:
    before = sha_in_status(probe)
    path = offered.format(**{k: str(v) for k, v in places.items()})
    result = probe.set_checkpoint(0, path)
    assert not result.successful, why
    assert "outside the allowed checkpoint directories" in result.reason, result.reason
    assert sha_in_status(probe) == before and policy.poll() is None  # the old weights keep acting


@pytest.mark.parametrize(
    "offered",
    [
        "{committee}/updates/good.safetensors",
        "updates/good.safetensors",
        "{extra}/extra.safetensors",
        "{outside}/link_in.safetensors",
    ],
)
def test_a_checkpoint_in_an_allowed_directory_is_taken(
    policy: subprocess.Popen[str], probe: Probe, places: dict[str, Path], offered: str
) -> None:
    path = offered.format(**{k: str(v) for k, v in places.items()})
    result = probe.set_checkpoint(0, path)
    assert result.successful, result.reason
    resolved = Path(path if os.path.isabs(path) else places["committee"] / path).resolve()
    wait_until(
        lambda: (probe.status("pacman_policy_0") or {}).get("checkpoint") == str(resolved),
        10,
        f"the policy to report {resolved}",
    )


def test_the_start_up_checkpoint_obeys_the_same_rule(places: dict[str, Path]) -> None:
    run = subprocess.run(
        policy_command(places["committee"], f"checkpoint:={places['stray']}"),
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run.stdout + run.stderr  # a configuration error: the launcher does not restart it
    assert "outside the allowed checkpoint directories" in run.stdout + run.stderr
