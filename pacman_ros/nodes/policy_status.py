"""A policy node's lifecycle state in its status on /diagnostics: the one owner of those keys.

For monitoring (pacman-ctl status, an aggregator). The selector learns which members are active from the
lifecycle itself (nodes/member_states.py), not from /diagnostics.
"""

from __future__ import annotations

MEMBER_KEY = "member"  # the member the policy node serves
STATE_KEY = "lifecycle_state"  # its lifecycle state label: unconfigured, inactive, active, finalized
ACTIVE = "active"


def policy_status_values(member: int, state: str) -> dict[str, object]:
    """The policy's part of the contract, to merge into its status values."""
    return {MEMBER_KEY: member, STATE_KEY: state}
