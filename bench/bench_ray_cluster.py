"""An experiment on a real two-node Ray cluster, and the worker node killed mid-trial (issue 30 item 8).

    sudo .venv/bin/python bench/bench_ray_cluster.py            # root: it makes two network namespaces

A Ray head in one network namespace and a worker node in another, joined by a veth pair (harness/
hosts.py, as the multi-host graph tests do: the addresses exist only inside the two namespaces). Each node
offers one CPU, so the experiment's two trials (a K=2 PACMAN committee and the single policy, one seed) run
one on each node. Once the trial on the worker has saved, the worker's raylet is SIGKILLed: Ray declares the
node dead, retries the trial (max_retries) on the head, and the retry resumes from the trial's last save.
The script then trains the same trial straight through, locally, and checks that the killed-and-resumed
trial ends with the same member checkpoints (the manifest's sha256 of each) as the straight one.

Not in make test: two Ray nodes take minutes to start and to notice a dead node on a 2-core machine.
Prints one JSON line; exit 0 when the trial moved node, resumed past step 0 and matches the straight run.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the two test hosts (harness/hosts.py, at the root)

from harness.hosts import Host, missing_tools, two_hosts  # noqa: E402
from pacman_ros.committee.directory import RESUME_NAME  # noqa: E402
from pacman_ros.committee.manifest import load_manifest  # noqa: E402
from pacman_ros.experiments.spec import parse_spec  # noqa: E402
from pacman_ros.experiments.trial import Trial, read_attempts, run_trial, trial_dir  # noqa: E402
from pacman_ros.rl.resume import ResumeError, read_resume_doc  # noqa: E402

RAY = str(Path(sys.executable).with_name("ray"))
SPEC = {
    "family": "halfcheetah_vel",
    "seeds": [0],
    "steps": 3000,
    "arms": [{"name": "pacman", "method": "gia", "k": 2, "epsilon": 0.8}, {"name": "single", "method": "single"}],
    "sac": {"hidden": [32, 32], "batch_size": 32, "learning_starts": 100},
    "save_every": 200,
    "cpus_per_trial": 1,
    "max_retries": 3,
    "evaluation": {"episodes": 1, "splits": ["test"], "max_tasks": 2},
}
ENV = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_MODE": "token", "PYTHONPATH": str(REPO)}  # ~/.ray/auth_token


def netns_of(pid: int) -> str:
    out = subprocess.run(["ip", "netns", "identify", str(pid)], capture_output=True, text=True)
    return out.stdout.strip()


def wait(what: str, check, timeout: float) -> object:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(1.0)
    raise TimeoutError(f"{what}: not within {timeout:.0f} s")


def _ray(host: Host, args: list[str]) -> None:
    done = subprocess.run([*host.prefix(ENV), *args], capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(args[:3])} in {host.netns}: {(done.stderr or done.stdout).strip()[-2000:]}")


def saved_steps(directory: Path) -> int:
    try:
        return int(min(read_resume_doc(directory / RESUME_NAME)["steps"]))
    except (ResumeError, OSError):
        return 0


def main() -> int:
    why = missing_tools()
    if why:
        print(json.dumps({"skipped": why}))
        return 0
    work = Path(tempfile.mkdtemp(prefix="pacman-ray-cluster-"))
    spec_path = work / "spec.yaml"
    spec_path.write_text(yaml.safe_dump(SPEC))
    out = work / "cluster"
    with two_hosts("ray") as (head, worker):
        address = f"{head.address}:6379"
        start = [RAY, "start", "--num-cpus", "1", "--disable-usage-stats"]
        # each node its own temp dir: their unix sockets live in the one filesystem the namespaces share
        # Each node its own temp dir: their unix sockets live in the one filesystem the namespaces share, and the
        # head's address file (ray_current_cluster) must not land in /tmp/ray, where every local ray.init() on
        # this machine would find it and try to join this cluster.
        _ray(head, [*start, "--head", "--port", "6379", "--node-ip-address", head.address, "--include-dashboard=false",
                    f"--temp-dir=/tmp/prh{os.getpid()}"])  # fmt: skip
        _ray(worker, [*start, "--address", address, "--node-ip-address", worker.address,
                      f"--temp-dir=/tmp/prw{os.getpid()}"])  # fmt: skip
        driver = subprocess.Popen(
            [*head.prefix(ENV), sys.executable, "-m", "pacman_ros.tools.experiment", str(spec_path), "--out", str(out),
             "--address", address, "--no-progress", "--json"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        spec = parse_spec(SPEC)
        trials = [Trial(a.name, 0) for a in spec.arms]

        def on_worker() -> Trial | None:
            for t in trials:
                attempts = read_attempts(trial_dir(out, t))
                if attempts and netns_of(attempts[-1]["pid"]) == worker.netns:
                    return t
            return None

        moved = wait("a trial on the worker node", on_worker, 600)
        assert isinstance(moved, Trial)
        wait("both trials started", lambda: all(read_attempts(trial_dir(out, t)) for t in trials), 600)
        placed = {t.name: netns_of(read_attempts(trial_dir(out, t))[-1]["pid"]) for t in trials}
        killed_at = wait("its first save", lambda: saved_steps(trial_dir(out, moved)), 600)
        raylets = [int(p) for p in subprocess.run(["ip", "netns", "pids", worker.netns], capture_output=True,
                                                  text=True).stdout.split()
                   if "raylet" in Path(f"/proc/{p}/cmdline").read_bytes().decode(errors="replace")]  # fmt: skip
        for pid in raylets:
            os.kill(pid, signal.SIGKILL)
        seen: dict[int, str] = {}  # each start's process and the node (namespace) it ran on, while it ran
        deadline = time.monotonic() + 1200
        while driver.poll() is None and time.monotonic() < deadline:
            for a in read_attempts(trial_dir(out, moved)):
                seen.setdefault(a["pid"], netns_of(a["pid"]))
            time.sleep(1.0)
        stdout, stderr = driver.communicate(timeout=60)
        attempts = read_attempts(trial_dir(out, moved))
        where = [(a["start_step"], seen.get(a["pid"]) or "not seen") for a in attempts]
        # no `ray stop`: it would stop every Ray on the machine; leaving the namespaces kills this cluster's
    for temp in Path("/tmp").glob(f"pr[hw]{os.getpid()}"):
        shutil.rmtree(temp, ignore_errors=True)
    straight = work / "straight"
    run_trial(spec.to_doc(), moved.arm, moved.seed, str(straight))
    shas = [[m.sha256 for m in load_manifest(trial_dir(d, moved)).members] for d in (out, straight)]
    report = {
        "placed": placed,
        "killed": moved.name,
        "killed_after_save_at_member_step": killed_at,
        "raylets_killed": len(raylets),
        "attempts": where,
        "driver_exit": driver.returncode,
        "same_members_as_straight_run": shas[0] == shas[1],
        "driver_stderr_tail": stderr.strip().splitlines()[-3:],
        "driver_stdout": stdout.strip()[-300:],
    }
    print(json.dumps(report))
    shutil.rmtree(work, ignore_errors=True)
    resumed = len(attempts) >= 2 and attempts[-1]["start_step"] > 0
    ok = driver.returncode == 0 and resumed and shas[0] == shas[1] and len(set(placed.values())) == 2
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
