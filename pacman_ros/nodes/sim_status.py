"""The sim's status on /diagnostics, as far as other nodes read it: the one owner of those keys.

A restarted selector learns the task the graph is running from the sim's periodic status (its own
latched selection died with it). The sim writes these keys, the selector reads them through
``following_task``; neither spells them out itself.
"""

from __future__ import annotations

from collections.abc import Mapping

TASK_KEY = "task_id"  # the task the sim runs
MEMBER_KEY = "selected_member"  # the member it takes actions from; NO_MEMBER before the first selection
NO_MEMBER = str(None)  # how Diagnostics writes "no member" (values are str()-ed)


def sim_status_values(task_id: str, gate: int | None) -> dict[str, object]:
    """The sim's part of the contract, to merge into its status values."""
    return {TASK_KEY: task_id, MEMBER_KEY: gate}


def following_task(values: Mapping[str, str]) -> str | None:
    """From one status's key/values: the task of the selection a sim follows ("" if it follows none yet), or
    None if the status is not a sim's."""
    if MEMBER_KEY not in values or TASK_KEY not in values:
        return None
    return values[TASK_KEY] if values[MEMBER_KEY] != NO_MEMBER else ""
