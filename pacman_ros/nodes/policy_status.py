"""A policy node's lifecycle state in its status on /diagnostics: the one owner of those keys.

The selector reads them to say in its own status which members are not active (a selected member that
is inactive is served by the sim's watchdog until it is activated again).
"""

from __future__ import annotations

from collections.abc import Mapping

MEMBER_KEY = "member"  # the member the policy node serves
STATE_KEY = "lifecycle_state"  # its lifecycle state label: unconfigured, inactive, active, finalized
ACTIVE = "active"


def policy_status_values(member: int, state: str) -> dict[str, object]:
    """The policy's part of the contract, to merge into its status values."""
    return {MEMBER_KEY: member, STATE_KEY: state}


def policy_state(values: Mapping[str, str]) -> tuple[int, str] | None:
    """From one status's key/values: (member, lifecycle state) if it is a policy node's status, else None."""
    if STATE_KEY not in values or MEMBER_KEY not in values:
        return None
    try:
        return int(values[MEMBER_KEY]), values[STATE_KEY]
    except ValueError:
        return None
