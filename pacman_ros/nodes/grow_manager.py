"""The selector's grow manager: a task outside the cover becomes a request, a worker, and at last a new member.

What to ask and when is committee/grow_requests.py's book; the files of a new member and the undo are
committee/growth.py's; the fine-tuning and the gate are the grow worker's (``python -m
pacman_ros.tools.grow_worker``, the training layer, started here as a process of its own, so that this node never
imports torch). This adapter declares the parameters, publishes every change of a request on /pacman/grow (each
state, latched for the last 20), serves ``~/grow`` (accept, retry, undo: pacman-ctl grow), starts the worker with
one torch thread and reads its JSON lines. The graph keeps serving the task with the nearest member all along.

A member joins in two steps: the worker writes its files and the manifest with K+1 members (atomically); the
launcher, which follows the committee's manifest (tools/launch_growth.py), starts ``pacman_policy_K`` and brings
it to active; once the selector learns it is active (nodes/member_states.py), it reloads the manifest, and the
next selection of the task (made at once for the current one) goes to member K. The undo runs the other way: the
manifest without K, the reload, then the launcher stops K's node. A worker that dies (killed, or out of memory)
fails its request with its last words; ``retry`` starts it again, and it resumes from its last save. The worker
dies with the selector (nodes/parent_watch.py).
"""

from __future__ import annotations

import json
import math
import os
import queue
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
from rclpy.node import Node

from pacman_msgs.msg import GrowRequest as GrowRequestMsg
from pacman_msgs.srv import Grow
from pacman_ros.committee.grow_requests import (
    ACCEPTED,
    ADDED,
    FAILED,
    GROW_MODES,
    OFF,
    REFUSED,
    TRAINING,
    UNDONE,
    GrowBook,
    GrowRequest,
    GrowRequestError,
)
from pacman_ros.committee.growth import GROWTH_DIR, GrowthError, grown_params, remove_member
from pacman_ros.committee.manifest import Manifest
from pacman_ros.nodes import parent_watch
from pacman_ros.nodes.member_states import MemberStates
from pacman_ros.nodes.parameters import declare
from pacman_ros.nodes.policy_status import ACTIVE
from pacman_ros.nodes.qos import GROW_SERVICE, GROW_TOPIC, create_graph_publisher
from pacman_ros.nodes.sim_time import Stamper, steady_timer
from pacman_ros.nodes.wire import to_wire

WORKER_MODULE = "pacman_ros.tools.grow_worker"
POLL_S = 0.2  # how often the worker's events and the new member's state are looked at
LAST_WORDS = 20  # stderr lines of a worker kept for the message of a failure


def used_request_ids(committee_dir: str, manifest: Manifest) -> frozenset[str]:
    """The grow request ids an earlier selector of this committee used: its grown members' and its staging
    folders' (committee/growth.py)."""
    staged = Path(committee_dir) / GROWTH_DIR
    folders = {entry.name for entry in staged.iterdir()} if staged.is_dir() else set()
    return frozenset(folders | {m.grow_request for m in manifest.members if m.grow_request})


def plain_number(value: float) -> str:
    """A number as the worker's command line takes it: positional, never with an exponent (argparse reads a
    negative number such as -1e-05 as an option)."""
    return np.format_float_positional(float(value), trim="-")


class GrowManager:
    """Grow requests of one selector: opened on uncovered selections, trained by a worker, added or undone."""

    def __init__(
        self,
        node: Node,
        committee_dir: str,
        manifest: Callable[[], Manifest],
        member_states: MemberStates,
        reload: Callable[[], None],
    ) -> None:
        self.node, self.committee_dir, self.manifest = node, committee_dir, manifest
        self.member_states, self.reload = member_states, reload
        mode = declare(node, "grow", OFF, f"Grow the committee for uncovered tasks: {', '.join(GROW_MODES)}.",
                       read_only=True)  # fmt: skip
        k = manifest().k
        max_members = declare(node, "max_members", k + 4, "Grow at most to this many members.", read_only=True)
        steps = declare(node, "grow_steps", 20000, "Env steps a new member is fine-tuned for.", read_only=True)
        interval = declare(node, "grow_interval_s", 60.0, "Seconds between two grow requests.", read_only=True)
        self.episodes = declare(node, "grow_episodes", 5, "Gate: evaluation episodes per member.", read_only=True)
        self.margin = declare(node, "grow_margin", 0.0, "Gate: the return a candidate must beat the nearest "
                              "member's by.", read_only=True)  # fmt: skip
        self.seed = declare(node, "grow_seed", 0, "Seed of the fine-tuning and of the gate's episodes.",
                            read_only=True)  # fmt: skip
        self.save_every = declare(node, "grow_save_every", 0, "Env steps between two saves of the worker (what a "
                                  "killed worker loses); 0: the worker's default.", read_only=True)  # fmt: skip
        taken = used_request_ids(committee_dir, manifest())
        try:
            self.book = GrowBook(mode, max_members, interval, steps, taken)
            self.book.check_bound(k)
        except ValueError as err:  # the graph serves as before: growth off, in one line
            node.get_logger().error(f"growth off: {err}")
            self.book = GrowBook(OFF, max_members, 0.0, 1)
        self.publisher = create_graph_publisher(node, GrowRequestMsg, GROW_TOPIC)
        node.create_service(Grow, GROW_SERVICE, self.on_grow)
        self.stamper = Stamper(node)
        self.worker: subprocess.Popen[str] | None = None
        self.reader: threading.Thread | None = None  # the worker's stdout, read to its end
        self.events: queue.Queue[dict[str, Any]] = queue.Queue()
        self.last_words: deque[str] = deque(maxlen=LAST_WORDS)
        self.joining: GrowRequest | None = None  # added by the worker, waiting for its policy node to be active
        if self.enabled:  # with growth off no worker runs and no member joins: nothing to look at
            steady_timer(node, POLL_S, self.poll)

    @property
    def enabled(self) -> bool:
        return self.book.mode != OFF

    def on_uncovered(self, task_id: str, params: Any, nearest: int, distance: float) -> None:
        """A selection outside every ball: a request, if the book opens one."""
        manifest = self.manifest()
        request = self.book.consider(
            task_id, params, nearest, distance, manifest.k, grown_params(manifest), time.monotonic()
        )
        if request is None:
            return
        self.node.get_logger().info(
            f"{request.id}: task {task_id} is outside every ball (member {nearest} at {distance:.4g} serves it); "
            + request.message
        )
        self.publish(request)
        if request.state == ACCEPTED:
            self.start(request)

    def on_grow(self, request: Grow.Request, response: Grow.Response) -> Grow.Response:
        """~/grow: accept an asked request, retry a failed one, or undo a grown member."""
        try:
            if request.command == "accept":
                done = self.book.accept(request.id)
                self.start(done)
            elif request.command == "retry":
                done = self.book.retry(request.id)
                self.start(done)
            elif request.command == "undo":
                done = self.undo(request.member)
            else:
                raise GrowRequestError(f"command {request.command!r}: expected accept, retry or undo")
        except (GrowRequestError, GrowthError) as err:
            response.success, response.message = False, str(err)
            return response
        response.success, response.message, response.request = True, done.message, self.message(done)
        return response

    def start(self, request: GrowRequest) -> None:
        """The worker for an accepted request, one torch thread, dying with this node."""
        request.state, request.message = TRAINING, f"fine-tuning member {request.nearest}'s copy"
        request.steps_done = 0  # until the worker says where it starts (a retry resumes from its last save)
        command = [
            sys.executable, "-m", parent_watch.__name__, WORKER_MODULE, "--committee", self.committee_dir,
            "--request-id", request.id, "--params", *[plain_number(p) for p in request.params],
            "--steps", str(request.steps_total), "--seed", str(self.seed), "--episodes", str(self.episodes),
            f"--margin={plain_number(self.margin)}", "--threads", "1",
            *([f"--save-every={self.save_every}"] if self.save_every > 0 else []),
        ]  # fmt: skip
        env = dict(os.environ, **{parent_watch.LAUNCHER_PID_VAR: str(os.getpid())})
        self.last_words.clear()
        self.worker = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True, env=env
        )
        self.reader = threading.Thread(target=self.read_events, args=(self.worker.stdout,), daemon=True)
        self.reader.start()
        threading.Thread(target=self.read_words, args=(self.worker.stderr,), daemon=True).start()
        self.node.get_logger().info(f"{request.id}: grow worker started (pid {self.worker.pid})")
        self.publish(request)

    def read_events(self, stream: IO[str]) -> None:
        for line in stream:
            try:
                event = json.loads(line)
            except json.JSONDecodeError:
                continue  # the worker's stdout holds its JSON lines only; anything else is not an event
            if isinstance(event, dict):
                self.events.put(event)

    def read_words(self, stream: IO[str]) -> None:
        for line in stream:
            self.last_words.append(line.rstrip())

    def poll(self) -> None:
        """The worker's events, its end, and a new member's policy node reaching active."""
        request = self.book.open_request()
        while True:
            try:
                event = self.events.get_nowait()
            except queue.Empty:
                break
            if request is not None:
                self.on_event(request, event)
        worker, reader = self.worker, self.reader
        ended = worker is not None and worker.poll() is not None and reader is not None and not reader.is_alive()
        if worker is not None and ended and self.events.empty():
            self.worker = None
            if request is not None and request.state == TRAINING:  # it ended without its last event
                words = " | ".join(w for w in list(self.last_words)[-3:] if w) or "no output"
                request.state = FAILED
                request.message = f"the grow worker exited with code {worker.returncode}: {words}"
                self.node.get_logger().error(f"{request.id}: {request.message} (pacman-ctl grow --retry {request.id})")
                self.publish(request)
        joining = self.joining
        if joining is not None:
            self.member_states.track(joining.member)
            if self.member_states.states.get(joining.member) == ACTIVE:
                self.joining = None
                self.reload()
                joining.message = f"member {joining.member} serves {joining.task_id}"
                self.node.get_logger().info(f"{joining.id}: {joining.message}")
                self.publish(joining)

    def on_event(self, request: GrowRequest, event: dict[str, Any]) -> None:
        kind = event.get("event")
        if kind == "start":
            request.steps_done = int(event.get("resumed_from", 0))
            if request.steps_done:
                request.message = f"fine-tuning member {request.nearest}'s copy, resumed from step {request.steps_done}"
        elif kind == "progress":
            request.steps_done = int(event.get("steps", request.steps_done))
        elif kind == "gate":
            request.candidate_return = float(event.get("candidate", math.nan))
            request.incumbent_return = float(event.get("incumbent", math.nan))
        elif kind == "added":
            request.state, request.member = ADDED, int(event["member"])
            request.message = f"member {request.member} written; waiting for pacman_policy_{request.member}"
            self.joining = request
        elif kind == "refused":
            request.state, request.message = REFUSED, str(event.get("reason", "the gate refused the candidate"))
        elif kind == "error":
            request.state, request.message = FAILED, str(event.get("reason", "the grow worker refused"))
        else:
            return
        if kind in ("added", "refused", "error"):
            log = self.node.get_logger().warning if kind != "added" else self.node.get_logger().info
            log(f"{request.id}: {request.message}")
        self.publish(request)

    def undo(self, member: int) -> GrowRequest:
        """Member ``member`` out of the committee: the manifest first, then the reload; the launcher stops its
        node once the manifest no longer names it."""
        entries = self.manifest().members
        entry = entries[member] if 0 <= member < len(entries) else None
        remove_member(self.committee_dir, member)  # GrowthError: not the last member, or not a grown one
        assert entry is not None  # remove_member refuses a member the manifest does not have
        self.reload()
        self.member_states.forget(member)
        request = self.book.grew(member) or GrowRequest(  # grown before this selector started
            id=entry.grow_request or "", task_id=entry.tasks[0] if entry.tasks else "", params=entry.representative,
            nearest=entry.grown_from if entry.grown_from is not None else -1, distance=math.nan, state=ADDED,
            steps_total=0, member=member,
        )  # fmt: skip
        request.state, request.message = UNDONE, f"member {member} removed"
        self.node.get_logger().info(f"{request.id or 'undo'}: {request.message}")
        self.publish(request)
        return request

    def message(self, request: GrowRequest) -> GrowRequestMsg:
        msg = GrowRequestMsg(
            id=request.id,
            task_id=request.task_id,
            nearest=request.nearest,
            distance=float(request.distance),
            state=request.state,
            steps_done=request.steps_done,
            steps_total=request.steps_total,
            member=request.member,
            candidate_return=float(request.candidate_return),
            incumbent_return=float(request.incumbent_return),
            message=request.message,
        )
        msg.parameters = to_wire(request.params)
        self.stamper.stamp(msg.header.stamp)
        return msg

    def publish(self, request: GrowRequest) -> None:
        self.publisher.publish(self.message(request))

    def status(self) -> dict[str, object]:
        """For the selector's status: the newest request, where it stands."""
        if not self.book.requests:
            return {"grow": self.book.mode}
        newest = self.book.requests[-1]
        return {
            "grow": self.book.mode,
            "grow_request": newest.id,
            "grow_state": newest.state,
            "grow_steps": f"{newest.steps_done}/{newest.steps_total}",
        }

    def close(self) -> None:
        """Stop a running worker (it would die with this process anyway: parent_watch)."""
        if self.worker is not None and self.worker.poll() is None:
            self.worker.terminate()
