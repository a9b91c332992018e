"""pacman-policies: several committee members served by one process (pacman-launch --composed).

One Python process per member costs each member an interpreter, numpy and rclpy (about 80 MiB resident), a DDS
participant, and a reader that receives every observation while the member stands by (docs/benchmarks.md). This
process serves the members named by ``--members`` instead. Each is still its own managed node,
``pacman_policy_<k>``, with its parameters (its params-file section, ``member`` set from ``--members``), its
lifecycle, its checkpoint swaps and its status, exactly as pacman-policy's. They share one DDS participant, one
background executor with one status timer for all (their statuses in one DiagnosticArray), and one control path:
one selection and one observation subscription, whose observations go to the selected member alone
(nodes/policy.py, ``serve``). A member standing by costs its share of a status a second, not a message per
control step.

    pacman-policies --members 0 1 2 --ros-args --params-file params/halfcheetah_vel.yaml

The node names come from ``--members``: a ``-r __node:=`` remap would rename every node of the process alike, and
is refused. A member shut down through the lifecycle ends the process, as it ends pacman-policy's (exit code 2 if
it never configured), and pacman-launch restarts or stops it as it would a policy node.
"""

from __future__ import annotations

import argparse

from pacman_ros.nodes.names import policy_node
from pacman_ros.nodes.policy import STATUS_PERIOD_S, PolicyNode, serve
from pacman_ros.nodes.runner import ConfigurationError, run_node
from pacman_ros.nodes.sim_time import steady_timer


class PolicyHost:
    """The members' policy nodes, one control loop for all of them."""

    def __init__(self, members: list[int]) -> None:
        named = " ".join(map(str, members))
        if len(set(members)) != len(members) or min(members) < 0:
            raise ConfigurationError(f"--members {named}: expected member indices (0, 1, ...), each once")
        self.nodes: list[PolicyNode] = []
        try:
            for member in members:
                self.nodes.append(PolicyNode(member, self.nodes[0].hot if self.nodes else None))
                if self.nodes[-1].get_name() != policy_node(member):  # a __node remap applies to every node
                    raise ConfigurationError(
                        f"the node of member {member} is named {self.nodes[-1].get_name()!r}: expected "
                        f"{policy_node(member)!r} (no -r __node:=... remap: it would name every member alike)"
                    )
        except BaseException:
            self.close()
            self.destroy_node()
            raise
        # One timer for every member's status, sent in one DiagnosticArray: each timer firing wakes the shared
        # executor, whose every wake walks all the members' services (K timers cost K such walks a second).
        steady_timer(self.nodes[0], STATUS_PERIOD_S, self.report_status)

    def report_status(self) -> None:
        self.nodes[0].diagnostics.send([node.status() for node in self.nodes])

    def run(self) -> bool:
        return serve(self.nodes[0].hot, self.nodes)

    def close(self) -> None:
        if self.nodes:
            self.nodes[0].hot.close()

    def destroy_node(self) -> None:
        for node in self.nodes:
            node.destroy_node()
        self.nodes = []


def main(argv: list[str] | None = None) -> int:
    def arguments(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--members", type=int, nargs="+", required=True, help="the members this process serves")

    return run_node(
        PolicyHost,
        argv,
        "pacman-policies",
        "Several committee members in one process: each its own managed policy node, one control path.",
        arguments,
    )


if __name__ == "__main__":
    raise SystemExit(main())
