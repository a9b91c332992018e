"""pacman-launch's plan: which processes one ROS 2 parameter file describes, checked as one graph before any
node starts (no rclpy: a bad file is one clear error, exit code 2).

The file is an ordinary ROS 2 parameter file (``node_name: ros__parameters: ...``; ``/**`` holds
parameters shared by every node). Its node names (nodes/names.py) say what runs:

    pacman_sim          sim_bridge.node           (pacman-sim)
    pacman_robot_bridge sim_bridge.robot_bridge   (pacman-robot-bridge: a robot in the sim's place, managed)
    pacman_selector     pacman_ros.nodes.selector (pacman-selector)
    pacman_policy_<k>   pacman_ros.nodes.policy   (pacman-policy, member k; one per committee member)

With ``--composed`` the members' policy nodes are served by one process, ``pacman_policies``
(pacman_ros.nodes.policy_host, pacman-policies): ``composed`` folds their specs into one.

The file may live with other nodes' sections (a robot's drivers: one line names them, and they are left
alone) and address ours with wildcard keys (``/**/pacman_sim:``, or ``/NS/pacman_sim:`` for the graph under
NS); a relative ``committee`` path is relative to the file, not to the working directory. The nodes get the
file as pacman-launch resolved it (written to a scratch directory when that changes anything).

Each node's command is ``python -m MODULE --ros-args -r __node:=<name> --params-file PARAMS.yaml`` (and
``-r __ns:=/NS`` with a namespace); ``select_nodes`` keeps the subset ``--only`` names. Starting and
supervising the processes is tools/launch.py's.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from pacman_ros.nodes import parent_watch
from pacman_ros.nodes.names import (
    BRIDGE,
    POLICY_HOST,
    POLICY_NODES,
    PREFIX,
    SELECTOR,
    SIM,
    policy_member,
    policy_node,
)

MODULES = {
    SIM: "sim_bridge.node",
    BRIDGE: "sim_bridge.robot_bridge",
    SELECTOR: "pacman_ros.nodes.selector",
    "policy": "pacman_ros.nodes.policy",
    POLICY_HOST: "pacman_ros.nodes.policy_host",
}
# A selector section with a task source (a joystick's or a planner's stream: docs/robot.md) runs the task stream,
# the selector that takes those messages as tasks, in the selector's place.
TASK_STREAM_MODULE, TASK_SOURCE_KEY = "pacman_ros.nodes.task_stream", "task_source"
WILDCARDS = ("/**", "**")


class LaunchError(Exception):
    """A parameter file the graph cannot start from; the message says what was expected."""


@dataclass
class NodeSpec:
    """One process of the graph."""

    name: str  # ROS node name (a host's: the launcher's name for it), the parameter file's section, the log prefix
    module: str  # python module started with ``python -m``
    extra_args: list[str] = field(default_factory=list)  # further ROS arguments (e.g. -p member:=0)
    managed: bool = False  # a lifecycle node the launcher brings to active (a host: its nodes are)
    hosted: list[str] = field(default_factory=list)  # a host's nodes (--composed: the members' policy nodes)
    grown: bool = False  # a member grown while a graph ran, which the parameter file has no section for

    def managed_nodes(self) -> list[str]:
        """The lifecycle nodes this process serves, which the launcher brings to active."""
        return self.hosted or ([self.name] if self.managed else [])

    def command(self, params_file: Path, namespace: str = "", watched: bool = False) -> list[str]:
        """``python -m MODULE --ros-args ...``; ``namespace`` (absolute, "" for the root) puts the node under it;
        ``watched`` runs MODULE through parent_watch (what the launcher starts: the node dies with it). A host
        names its nodes itself, from ``--members``."""
        remap_ns = ["-r", f"__ns:={namespace}"] if namespace else []
        watch = [parent_watch.__name__] if watched else []
        members = [str(policy_member(n)) for n in self.hosted]
        naming = ["--members", *members, "--ros-args"] if self.hosted else ["--ros-args", "-r", f"__node:={self.name}"]
        return [
            sys.executable,
            "-m",
            *watch,
            self.module,
            *naming,
            *remap_ns,
            "--params-file",
            str(params_file),
            *self.extra_args,
        ]


def section_node(key: str, namespace: str = "") -> str:
    """The node a section key addresses in a graph under ``namespace``: ``/**`` as it is; ``name``, ``/name`` and
    the wildcard keys ``/**/name``, ``/*/name`` name the node; ``/ns/name`` does when ``ns`` is the graph's, else
    it is another node's section, kept under its key (absolute, so no graph node has that name)."""
    if key in WILDCARDS:
        return key
    prefix, _, name = key.lstrip("/").rpartition("/")
    return name if prefix in ("", "**", "*") or f"/{prefix}" == namespace else "/" + key.lstrip("/")


def file_relative(path: Path, key: str, value: Any) -> Any:
    """A parameter's value as the nodes get it: a relative ``committee`` is relative to the file, made absolute."""
    if key == "committee" and isinstance(value, str) and value and not os.path.isabs(value):
        return str((path.resolve().parent / value).resolve())
    return value


def read_params_file(path: Path, namespace: str = "") -> dict[str, dict[str, Any]]:
    """Node name (or wildcard) -> its ros__parameters, checked for the ROS 2 parameter-file shape; sections that
    address the same node (``pacman_sim`` and ``/**/pacman_sim``) merged in file order; ``committee`` paths
    relative to the file made absolute."""
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as err:
        raise LaunchError(f"{path}: cannot read: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise LaunchError(f"{path}: not YAML: {err}") from None
    if not isinstance(doc, dict) or not doc:
        raise LaunchError(f"{path}: expected a mapping of node names to {{ros__parameters: ...}}")
    sections: dict[str, dict[str, Any]] = {}
    for key, body in doc.items():
        name = section_node(str(key), namespace)
        if not isinstance(body, dict) or not isinstance(body.get("ros__parameters"), dict) or len(body) != 1:
            raise LaunchError(f"{path}: section {key!r}: expected exactly one key 'ros__parameters' holding a mapping")
        params = {str(k): file_relative(path, str(k), v) for k, v in body["ros__parameters"].items()}
        sections.setdefault(name, {}).update(params)
    return sections


def plan(path: Path, namespace: str = "") -> list[NodeSpec]:
    """The processes a parameter file describes, after checking it is one consistent graph. Sections of nodes
    that are not the graph's (a robot's drivers, another namespace's nodes) are left to them: one line names them."""
    sections = read_params_file(path, namespace)
    shared: dict[str, Any] = {}
    for wildcard in WILDCARDS:
        shared.update(sections.pop(wildcard, {}))
    others = [name for name in sections if not name.startswith(PREFIX)]
    if others:
        print(f"[launch] {path}: ignoring the sections of other nodes: {', '.join(others)}", file=sys.stderr)
    sections = {name: params for name, params in sections.items() if name not in others}
    specs: list[NodeSpec] = []
    members: dict[int, str] = {}
    for name, params in sections.items():
        if name in (SIM, SELECTOR, BRIDGE):
            streams = name == SELECTOR and TASK_SOURCE_KEY in {**shared, **params}
            specs.append(NodeSpec(name, TASK_STREAM_MODULE if streams else MODULES[name], managed=name == BRIDGE))
            continue
        k = policy_member(name)
        if k is None:
            raise LaunchError(f"{path}: unknown node {name!r}: expected {SIM} or {BRIDGE}, {SELECTOR}, {POLICY_NODES}")
        member = params.get("member", shared.get("member"))
        if member is not None and member != k:
            raise LaunchError(f"{path}: node {name} sets member {member!r}: expected {k} (the number in its name)")
        members[k] = name
        extra = [] if member is not None else ["-p", f"member:={k}"]
        specs.append(NodeSpec(name, MODULES["policy"], extra, managed=True))
    if SELECTOR not in sections:
        raise LaunchError(f"{path}: no {SELECTOR} section: the graph needs one {SELECTOR}")
    if (SIM in sections) == (BRIDGE in sections):
        raise LaunchError(f"{path}: expected one {SIM} section or one {BRIDGE} section (a robot), not both or none")
    if not members:
        raise LaunchError(f"{path}: no {POLICY_NODES} section: the graph needs one policy node per member")

    def value(node: str, key: str, default: Any = None) -> Any:
        return sections[node].get(key, shared.get(key, default))

    committee = value(SELECTOR, "committee")
    if not committee:
        raise LaunchError(f"{path}: {SELECTOR} has no 'committee' parameter (a committee directory)")
    grown = check_committee(
        path,
        Path(committee),
        members,
        value(SIM, "family", "halfcheetah_vel") if SIM in sections else None,
        {name: value(name, "committee") for name in [*members.values(), *([BRIDGE] if BRIDGE in sections else [])]},
    )
    return specs + [member_spec(k) for k in grown]


def member_spec(member: int) -> NodeSpec:
    """The policy node of a member the params file has no section for (a grown one): its member as a parameter."""
    return NodeSpec(policy_node(member), MODULES["policy"], ["-p", f"member:={member}"], managed=True, grown=True)


def composed(specs: list[NodeSpec]) -> list[NodeSpec]:
    """``specs`` with the policy nodes of the parameter file's members served by one process (pacman-policies,
    nodes/policy_host.py), in the place of the first. A grown member keeps a process of its own, as one grown while
    the graph runs gets (tools/launch_growth.py), so that undoing it stops that process alone."""
    members = [s for s in specs if policy_member(s.name) is not None and not s.grown]
    if not members:
        return specs
    host = NodeSpec(POLICY_HOST, MODULES[POLICY_HOST], managed=True, hosted=[s.name for s in members])
    first = specs.index(members[0])
    rest = [s for s in specs if s not in members]
    return [*rest[:first], host, *rest[first:]]


def committee_of(path: Path, namespace: str = "") -> Path:
    """The selector's committee directory in a parameter file that ``plan`` accepted."""
    sections = read_params_file(path, namespace)
    shared = {k: v for wildcard in WILDCARDS for k, v in sections.get(wildcard, {}).items()}
    return Path(str(sections[SELECTOR].get("committee", shared.get("committee"))))


def namespaced_params(path: Path, namespace: str, scratch: Path) -> Path:
    """The parameter file the nodes get: each node's section keyed by its name in ``namespace`` (/robot1/pacman_sim:
    ...; ``pacman_sim:`` in the root), sections of one node merged, committee paths absolute; ``path`` itself when
    that changes nothing.

    ROS 2 matches a section to a node's fully qualified name, so ``pacman_sim:`` would no longer reach a
    node remapped to /robot1; the shared ``/**`` section matches everywhere and stays as it is, and so do other
    nodes' sections (absolute keys).
    """
    sections = read_params_file(path, namespace)
    doc = {
        (name if name in WILDCARDS or name.startswith("/") or not namespace else f"{namespace}/{name}"): {
            "ros__parameters": params
        }
        for name, params in sections.items()
    }
    if doc == yaml.safe_load(path.read_text()):
        return path.resolve()
    out = scratch / f"{path.stem}{namespace.replace('/', '.')}.yaml"
    out.write_text(
        f"# {path.resolve()} for the nodes under {namespace or '/'} (written by pacman-launch)\n"
        + yaml.safe_dump(doc, sort_keys=False)
    )
    return out


def select_nodes(specs: list[NodeSpec], only: str) -> list[NodeSpec]:
    """The nodes named in ``only`` (comma-separated; "" for all), refusing names the graph does not have."""
    if not only:
        return specs
    wanted = [name.strip() for name in only.split(",") if name.strip()]
    known = [s.name for s in specs]
    unknown = [name for name in wanted if name not in known]
    if unknown or not wanted:
        raise LaunchError(f"--only {only!r}: expected node names of this graph ({', '.join(known)}); got {unknown}")
    return [s for s in specs if s.name in wanted]


def check_committee(
    path: Path, committee: Path, members: dict[int, str], sim_family: str | None, policy_committees: dict[str, Any]
) -> list[int]:
    """One policy per member of the selector's committee, all on that committee (a robot bridge too), the sim
    (``sim_family``; None: a robot bridge) on its family. A member grown while a graph ran (committee/growth.py)
    needs no section: the grown members without one are returned, for the plan to start their nodes."""
    from pacman_ros.committee.manifest import ManifestError, load_manifest  # keeps --help fast

    try:
        manifest = load_manifest(committee)
    except ManifestError as err:
        raise LaunchError(f"{path}: {SELECTOR} parameter 'committee': {err}") from None
    grown = sorted(m.index for m in manifest.members if m.grown_from is not None and m.index not in members)
    expected = set(range(manifest.k)) - set(grown)
    if set(members) != expected:
        missing, extra = sorted(expected - set(members)), sorted(set(members) - expected)
        raise LaunchError(
            f"{path}: the committee has {manifest.k} members: expected {policy_node(0)}..{policy_node(manifest.k - 1)}"
            + (f"; missing {missing}" if missing else "")
            + (f"; no member {extra}" if extra else "")
        )
    for name, directory in policy_committees.items():
        if not directory or Path(directory).resolve() != committee.resolve():
            raise LaunchError(
                f"{path}: {name} parameter 'committee' is {directory!r}: expected the selector's {str(committee)!r}"
            )
    if sim_family is not None and sim_family != manifest.family:
        raise LaunchError(
            f"{path}: {SIM} parameter 'family' is {sim_family!r} but the committee serves {manifest.family!r}"
        )
    return grown
