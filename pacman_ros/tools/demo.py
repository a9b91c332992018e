"""pacman-demo: the whole mission on the shipped HalfCheetahVel committee, in one command.

It starts the graph with pacman-launch (sim, selector, one policy process per member, over DDS on
loopback), then plays a script on /pacman/task: training targets, held-out targets and one target
outside every epsilon-ball; each task gets a fresh lock-step episode (the sim's ~/reset). During
one episode it swaps the acting member's checkpoint at run time (a parameter set on that policy node).
At the end it prints a table per task (selected member, covered, mean |velocity -
target| over the second half of the episode, return, and the oracle best member's return,
evaluated offline with the same policies) and writes a PNG of target and actual velocity over
time, coloured by the acting member, with the swap marked. pacman-record records the whole run to
run.mcap; the velocities, the acting members and the plot are read back from that recording.

Exit code 0 only when every task ran and every node shut down cleanly.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from pacman_ros.committee.directory import checkpoint_path
from pacman_ros.committee.manifest import Manifest, load_manifest
from pacman_ros.nodes.qos import ACTION_TOPIC, OBSERVATION_TOPIC
from pacman_ros.tasks.registry import get_family
from pacman_ros.tools.launch import read_params_file
from pacman_ros.tools.record import FIRST, READY

DEFAULT_PARAMS = "params/halfcheetah_vel.yaml"
VELOCITY_INDEX = 8  # HalfCheetah-v5 observation: qpos[1:] (8 values), then qvel; qvel[0] is forward velocity
# The step at which the swap is asked for: the answer comes some way into the 200-step episode. Lock-step
# runs at 1,000+ steps/s, and on a busy 2-core machine the answer has come up to 113 steps later.
SWAP_STEP = 50
CONTROL_DT = 0.05  # HalfCheetah's control step, in simulated seconds
GRAPH_TIMEOUT_S = 60.0
EPISODE_TIMEOUT_S = 60.0
SWAP_ATTEMPTS = 5


@dataclass(frozen=True)
class ScriptedTask:
    task_id: str
    target: float
    kind: str  # "train", "test" or "out of cover"


@dataclass
class TaskRun:
    """What the graph did on one scripted task."""

    task: ScriptedTask
    member: int = -1
    covered: bool = False
    distance: float = float("nan")
    episode_return: float = float("nan")
    length: int = 0
    episode: int = -1  # the sim's episode number (observations and actions carry it)
    steps: int = 0  # the latest step seen live (the swap waits for it)
    velocities: list[float] = field(default_factory=list)  # from the recording
    members: list[int] = field(default_factory=list)  # the member whose action led to each state, from the recording
    oracle_member: int = -1
    oracle_return: float = float("nan")

    @property
    def tracking_error(self) -> float:
        """Mean |velocity - target| over the second half of the episode."""
        half = np.asarray(self.velocities[len(self.velocities) // 2 :])
        return float(np.mean(np.abs(half - self.task.target))) if half.size else float("nan")


def out_of_cover_target(manifest: Manifest, low: float = 0.0, high: float = 3.0) -> float | None:
    """The target in [low, high] farthest from every representative, if it lies outside every ball."""
    grid = np.round(np.linspace(low, high, 3001), 3)
    distance = np.min(np.abs(grid[:, None] - manifest.representatives[None, :, 0]), axis=1)
    best = int(np.argmax(distance))
    return float(grid[best]) if distance[best] > manifest.epsilon else None


def script(manifest: Manifest) -> list[ScriptedTask]:
    """One training target per member (its cluster's median), two held-out targets, one uncovered target."""
    params = {t.task_id: float(t.params[0]) for t in manifest.tasks}
    split = {t.task_id: t.split for t in manifest.tasks}
    chosen: list[ScriptedTask] = []
    for member in manifest.members:
        ids = sorted((i for i in member.tasks if split[i] == "train"), key=params.__getitem__)
        if ids:
            task_id = ids[len(ids) // 2]
            chosen.append(ScriptedTask(task_id, params[task_id], "train"))
    held_out = sorted(
        (t for t in get_family(manifest.family).tasks("test") if manifest.select(t.params).covered),
        key=lambda t: float(t.params[0]),
    )
    for t in (held_out[len(held_out) // 4], held_out[3 * len(held_out) // 4]) if held_out else ():
        chosen.append(ScriptedTask(t.task_id, float(t.params[0]), "test"))
    outside = out_of_cover_target(manifest)
    if outside is not None:
        chosen.append(ScriptedTask(f"vel_{outside:.3f}", outside, "out of cover"))
    return chosen


def oracle(committee: Path, runs: list[TaskRun]) -> None:
    """Every member on every scripted task, offline and deterministic: the paper's best-member oracle."""
    from pacman_ros.rl.evaluate import evaluate_committee

    results = evaluate_committee(committee, episodes=1, task_ids=[r.task.task_id for r in runs])
    for run, result in zip(runs, results, strict=True):
        run.oracle_member, run.oracle_return = result.oracle, result.oracle_score.mean_return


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


def read_recording(path: Path, runs: list[TaskRun]) -> None:
    """Each run's velocity per step and the member whose action led to that state, from the recording."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from pacman_msgs.msg import Action, Observation

    velocity: dict[tuple[int, int], float] = {}
    acted: dict[tuple[int, int], int] = {}
    with open(path, "rb") as f:
        topics = ["/" + OBSERVATION_TOPIC, "/" + ACTION_TOPIC]  # the demo's graph runs in the root namespace
        for _, channel, message in make_reader(f).iter_messages(topics=topics):
            if channel.topic == topics[0]:
                obs = deserialize_message(message.data, Observation)
                velocity[(obs.episode, obs.step)] = float(obs.observation[VELOCITY_INDEX])
            else:
                action = deserialize_message(message.data, Action)
                acted[(action.episode, action.step)] = action.member
    for run in runs:
        steps = sorted(s for e, s in velocity if e == run.episode and s > 0)
        run.velocities = [velocity[(run.episode, s)] for s in steps]
        run.members = [acted.get((run.episode, s - 1), run.member) for s in steps]


def drive(runs: list[TaskRun], swap_at: tuple[int, int], swap_file: Path, log) -> dict:
    """Play the script on the running graph; returns what happened around the checkpoint swap."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from std_srvs.srv import Trigger

    from pacman_msgs.msg import CommitteeSelection, EpisodeResult, Observation, TaskDescriptor
    from pacman_ros.nodes.names import policy_node
    from pacman_ros.nodes.qos import EPISODE_TOPIC, OBSERVATION_TOPIC, SELECTION_TOPIC, TASK_TOPIC, TOPIC_QOS
    from pacman_ros.nodes.sim_reset import RESET_SERVICE, started_episode
    from pacman_ros.tools.ctl import Session

    session = Session()
    node = session.node
    state: dict = {"selection": None, "result": None, "run": None}

    def on_observation(msg: Observation) -> None:
        run = state["run"]
        if run is not None and msg.episode == run.episode:
            run.steps = msg.step

    def on_selection(msg: CommitteeSelection) -> None:
        state["selection"] = msg

    def on_result(msg: EpisodeResult) -> None:  # the episode the reset cut reports too, and the one after
        run = state["run"]
        if run is not None and msg.episode == run.episode:
            state["result"] = msg

    task_pub = node.create_publisher(TaskDescriptor, TASK_TOPIC, TOPIC_QOS[TASK_TOPIC])
    node.create_subscription(Observation, OBSERVATION_TOPIC, on_observation, TOPIC_QOS[OBSERVATION_TOPIC])
    node.create_subscription(CommitteeSelection, SELECTION_TOPIC, on_selection, TOPIC_QOS[SELECTION_TOPIC])
    node.create_subscription(EpisodeResult, EPISODE_TOPIC, on_result, TOPIC_QOS[EPISODE_TOPIC])
    reset = node.create_client(Trigger, RESET_SERVICE)
    swap: dict = {"task": swap_at[0], "step": swap_at[1], "member": -1, "accepted": False, "reason": ""}

    def start_episode(run: TaskRun) -> None:
        future = reset.call_async(Trigger.Request())
        if not session.spin_until(future.done, GRAPH_TIMEOUT_S) or not future.result().success:
            raise RuntimeError(f"the sim did not reset for {run.task.task_id}")
        run.episode, run.steps = started_episode(future.result().message), 0
        state["result"], state["run"] = None, run

    def swap_inside_the_episode(run: TaskRun, client: AsyncParameterClient) -> None:
        """Set the checkpoint once the episode reaches the swap step. At 1,000 steps/s an episode lasts 0.2 s:
        on a busy machine it can end before the demo sees that step or before the answer comes, and then the
        swap did not fall inside it: the episode is played again and the same file set again."""
        for attempt in range(1, SWAP_ATTEMPTS + 1):
            session.spin_until(lambda: run.steps >= swap_at[1] or state["result"] is not None, EPISODE_TIMEOUT_S)
            swap["member"] = run.member
            answer = client.set_parameters([Parameter("checkpoint", Parameter.Type.STRING, str(swap_file))])
            session.spin_until(answer.done, GRAPH_TIMEOUT_S)
            outcome = answer.result().results[0] if answer.done() else None
            swap["accepted"] = bool(outcome and outcome.successful)
            swap["reason"] = outcome.reason if outcome else "no answer"
            swap["step"] = run.steps
            if not swap["accepted"] or (run.steps >= swap_at[1] and state["result"] is None):
                verdict = "accepted" if swap["accepted"] else "refused: " + swap["reason"]
                log(f"  checkpoint swap on member {run.member} at step {swap['step']}: {verdict}")
                return
            log(f"  the episode ended before the swap was answered (try {attempt}): playing it again")
            start_episode(run)
        raise RuntimeError(f"no checkpoint swap fell inside an episode in {SWAP_ATTEMPTS} tries")

    try:
        if not session.spin_until(lambda: reset.service_is_ready() and state["selection"] is not None, GRAPH_TIMEOUT_S):
            raise RuntimeError(f"the graph did not come up within {GRAPH_TIMEOUT_S:g} s (see the launch log)")
        for index, run in enumerate(runs):
            log(f"task {index + 1}/{len(runs)}: {run.task.task_id} ({run.task.kind})")
            task_pub.publish(TaskDescriptor(task_id=run.task.task_id))
            if not session.spin_until(lambda: state["selection"].task_id == run.task.task_id, GRAPH_TIMEOUT_S):
                raise RuntimeError(f"no selection for {run.task.task_id} within {GRAPH_TIMEOUT_S:g} s")
            selection = state["selection"]
            run.member, run.covered, run.distance = selection.member, selection.covered, selection.distance
            if index == swap_at[0]:  # discover the parameter services first: at 1,000+ steps/s that takes an episode
                client = AsyncParameterClient(node, policy_node(run.member))
                client.wait_for_services(timeout_sec=GRAPH_TIMEOUT_S)
            start_episode(run)
            if index == swap_at[0]:
                swap_inside_the_episode(run, client)
            if not session.spin_until(lambda: state["result"] is not None, EPISODE_TIMEOUT_S):
                raise RuntimeError(f"episode of {run.task.task_id} did not finish within {EPISODE_TIMEOUT_S:g} s")
            state["run"] = None
            run.episode_return, run.length = state["result"].episode_return, state["result"].length
    finally:
        session.close()
    return swap


def table(runs: list[TaskRun]) -> str:
    header = (
        f"{'task':<11} {'kind':<13} {'member':>6} {'covered':>7} {'dist':>6} {'|v-target|':>10} "
        f"{'return':>9} {'oracle':>6} {'oracle return':>13}"
    )
    lines = [header, "-" * len(header)]
    for r in runs:
        lines.append(
            f"{r.task.task_id:<11} {r.task.kind:<13} {r.member:>6} {'yes' if r.covered else 'NO':>7} "
            f"{r.distance:>6.3f} {r.tracking_error:>10.3f} {r.episode_return:>9.1f} "
            f"{r.oracle_member:>6} {r.oracle_return:>13.1f}"
        )
    return "\n".join(lines)


def plot(runs: list[TaskRun], swap: dict, path: Path) -> None:
    """Target and actual velocity over simulated time, coloured by the acting member."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = plt.get_cmap("tab10")
    fig, ax = plt.subplots(figsize=(12, 4.5))
    start, seen = 0, set()
    swap_time = None
    for index, run in enumerate(runs):
        t = (start + np.arange(max(len(run.velocities), 1))) * CONTROL_DT  # one point of time for a lost episode
        v = np.asarray(run.velocities)
        for member in sorted(set(run.members)):
            mask = np.asarray(run.members) == member
            label = f"member {member}" if member not in seen else None
            seen.add(member)
            ax.plot(t[mask], v[mask], ".", ms=2.5, color=colours(member), label=label)
        ax.plot([t[0], t[-1]], [run.task.target] * 2, "k--", lw=1.2, label="target" if index == 0 else None)
        ax.text(t[len(t) // 2], -0.55, f"{run.task.task_id}\n{run.task.kind}", ha="center", va="top", fontsize=7)
        if not run.covered:
            ax.axvspan(t[0], t[-1], color="red", alpha=0.08, label="out of cover")
        if index == swap["task"] and swap["member"] >= 0:
            swap_time = (start + swap["step"]) * CONTROL_DT
        start += len(t) + 10
    if swap_time is not None:
        ax.axvline(
            swap_time,
            color="purple",
            lw=1.5,
            label=f"checkpoint swap (member {swap['member']}, {'accepted' if swap['accepted'] else 'refused'})",
        )
    ax.set_xlabel("simulated time (s); one lock-step episode per task")
    ax.set_ylabel("forward velocity (m/s)")
    ax.set_ylim(-1.3, 3.8)
    ax.set_title("pacman-demo: HalfCheetahVel committee on the ROS 2 graph")
    ax.legend(loc="upper left", fontsize=8, ncols=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pacman-demo", description=__doc__.split("\n\n")[0])
    p.add_argument("--params", default=DEFAULT_PARAMS, help=f"graph parameter file (default {DEFAULT_PARAMS})")
    p.add_argument("--out", default="out/demo", help="folder for the table, JSON, plot and launch log")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    params = Path(args.params)
    out = Path(args.out)
    try:
        committee = Path(read_params_file(params)["/**"]["committee"])
        manifest = load_manifest(committee)
    except (OSError, KeyError, ValueError) as err:
        print(f"pacman-demo: cannot use {params}: {err}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)

    def log(text: str) -> None:
        print(f"[pacman-demo] {text}", file=sys.stderr, flush=True)

    runs = [TaskRun(t) for t in script(manifest)]
    log(f"committee {committee}: K={manifest.k}, epsilon={manifest.epsilon}, {len(runs)} scripted tasks")
    log("oracle: every member on every scripted task, offline")
    oracle(committee, runs)
    # The swap: the acting member of the second task gets a new checkpoint file during its episode.
    # The file is a copy of its own weights under another name, so the control must not
    # flinch; a refused or slow swap would show in the plot as a gap or a jump.
    swap_task = 1 if len(runs) > 1 else 0
    swap_member = manifest.select(np.array([runs[swap_task].task.target])).member
    swap_file = (committee / "updates" / f"member_{swap_member}_v2.safetensors").resolve()
    swap_file.parent.mkdir(exist_ok=True)
    shutil.copyfile(checkpoint_path(committee, manifest.members[swap_member]), swap_file)

    recording = out / "run.mcap"
    log(f"recording the run: pacman-record --out {recording} (log: {out / 'record.log'})")
    recorder = ToolProcess(["pacman_ros.tools.record", "--out", str(recording)], out / "record.log")
    error = "" if recorder.wait_line(READY, GRAPH_TIMEOUT_S) else "pacman-record did not start (see record.log)"
    swap: dict = {"task": swap_task, "step": 0, "member": -1, "accepted": False, "reason": ""}
    code = -1
    if not error:
        log(f"starting the graph: pacman-launch {params} (log: {out / 'launch.log'})")
        graph = ToolProcess(["pacman_ros.tools.launch", str(params)], out / "launch.log")
        try:
            # The table and plot read each episode's velocities from the recording, and an episode lasts 0.2 s:
            # before the first one the recorder must hold the sim's observations, which flow from its start
            # (an idle clean clone's recording once missed the whole first episode).
            if not recorder.wait_line(f"{FIRST} /{OBSERVATION_TOPIC}", GRAPH_TIMEOUT_S):
                raise RuntimeError(f"pacman-record got no observation within {GRAPH_TIMEOUT_S:g} s (see record.log)")
            swap = drive(runs, (swap_task, SWAP_STEP), swap_file, log)
        except (RuntimeError, KeyboardInterrupt) as err:
            error = str(err) or type(err).__name__
        finally:
            code = graph.stop()
        log(f"graph shut down with exit code {code}")
    record_code = recorder.stop()
    if error or record_code != 0:
        print(f"pacman-demo: {error or f'pacman-record exited with code {record_code}'}", file=sys.stderr)
        return 1
    read_recording(recording, runs)
    for run in runs:
        if len(run.velocities) < run.length:  # a reliable writer drops what a starved reader has not taken
            log(
                f"the recording holds {len(run.velocities)} of the {run.length} steps of {run.task.task_id}'s "
                "episode: the recorder fell behind (a loaded machine); its table row and plot are partial"
            )
    print(table(runs))
    plot(runs, swap, out / "demo.png")
    (out / "demo.json").write_text(
        json.dumps(
            {
                "tasks": [
                    {
                        **asdict(r.task),
                        "member": r.member,
                        "covered": r.covered,
                        "distance": r.distance,
                        "tracking_error": r.tracking_error,
                        "return": r.episode_return,
                        "length": r.length,
                        "oracle_member": r.oracle_member,
                        "oracle_return": r.oracle_return,
                    }
                    for r in runs
                ],
                "swap": swap,
                "launch_exit_code": code,
                "recording": str(recording),
            },
            indent=2,
        )
    )
    log(f"wrote {out / 'demo.png'} and {out / 'demo.json'}")
    complete = all(r.length > 0 for r in runs) and swap["accepted"]
    return 0 if code == 0 and complete else 1


if __name__ == "__main__":
    sys.exit(main())
