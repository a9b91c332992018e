"""pacman-demo's part on the running graph, over DDS: publish each scripted task, reset the sim for a fresh
lock-step episode, swap the acting member's checkpoint inside one episode, and collect the selections and
episode results."""

from __future__ import annotations

from pathlib import Path

from pacman_ros.tools.demo_tasks import TaskRun

GRAPH_TIMEOUT_S = 60.0
EPISODE_TIMEOUT_S = 60.0
SWAP_ATTEMPTS = 5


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
