"""What pacman-ctl status waits for: every part of one graph, named by its role in its status."""

from __future__ import annotations

from pacman_ros.nodes.graph_parts import missing_parts

SELECTOR = {"role": "selector", "k": "3", "member": "1"}  # a selector's own "member" is its selection
WORLD = {"role": "world", "mode": "lockstep"}


def member(index: int) -> dict[str, str]:
    return {"role": "member", "member": str(index), "lifecycle_state": "active"}


def test_a_whole_graph_misses_nothing() -> None:
    assert missing_parts([SELECTOR, WORLD, member(0), member(1), member(2)]) == []


def test_the_selectors_k_names_the_members_not_yet_heard() -> None:
    assert missing_parts([SELECTOR, WORLD, member(1)]) == ["members 0, 2 (of 3)"]
    assert missing_parts([member(2), member(0), WORLD, SELECTOR]) == ["member 1 (of 3)"]


def test_without_the_selector_its_members_and_the_world_are_still_asked_for() -> None:
    assert missing_parts([WORLD]) == ["the selector", "the members"]
    assert missing_parts([member(0)]) == ["the selector", "a world (pacman_sim or a robot bridge)"]


def test_statuses_of_other_nodes_are_no_part() -> None:
    others = [{"mode": "robot"}, {"member": "0"}, {"role": "recorder"}, {"role": "selector", "k": "three"}]
    assert missing_parts([*others, {"role": "member", "member": "-1"}]) == [
        "the selector",
        "the members",
        "a world (pacman_sim or a robot bridge)",
    ]
