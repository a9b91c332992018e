"""The parts of one PACMAN graph as their statuses on /diagnostics name them: the one owner of that contract.

A graph in a namespace is one selector (its status says how many members the committee has), one policy
node per member and one world (the MuJoCo sim or a robot bridge). pacman-ctl status waits until it has
heard every part, not only the nodes its fresh DDS participant has discovered so far: on a loaded machine
the nodes of one graph are discovered seconds apart, and a status printed after the first two would read as
a graph that lost its selector.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from pacman_ros.nodes.names import SIM
from pacman_ros.nodes.policy_status import MEMBER_KEY

ROLE_KEY = "role"  # in every node's periodic status
SELECTOR, MEMBER, WORLD = "selector", "member", "world"
COMMITTEE_SIZE_KEY = "k"  # in the selector's status: the committee's member count


def missing_parts(statuses: Iterable[Mapping[str, str]]) -> list[str]:
    """The parts of one graph not among ``statuses`` (each one periodic status's key/values); [] when none is.

    Without a selector's status the member count is unknown, so only "the members" can be missing. A status
    whose count or index is not a number (not one of ours) is no part.
    """
    k: int | None = None  # the committee size, from the first selector's status
    members: set[int] = set()
    world = False
    for values in statuses:
        role = values.get(ROLE_KEY)
        if role == SELECTOR and k is None and values.get(COMMITTEE_SIZE_KEY, "").isdigit():
            k = int(values[COMMITTEE_SIZE_KEY])
        elif role == MEMBER and values.get(MEMBER_KEY, "").isdigit():
            members.add(int(values[MEMBER_KEY]))
        world = world or role == WORLD
    missing = [] if k is not None else ["the selector"]
    if k is not None and (absent := sorted(set(range(k)) - members)):
        missing.append(f"member{'s' if len(absent) > 1 else ''} {', '.join(map(str, absent))} (of {k})")
    elif k is None and not members:
        missing.append("the members")
    if not world:
        missing.append(f"a world ({SIM} or a robot bridge)")
    return missing
