"""The answer of the sim's ~/reset service: the number of the episode it started, the one owner of that text.

std_srvs/Trigger has no field for it, so it travels in the answer's message. A caller that resets and then
waits for "its" episode needs the number: the episode the reset cut reports its result after the reset,
and in lock-step the next episode starts as soon as one ends, so neither "the next result" nor "the latest
observation" is safely the new episode's. Observations, actions and EpisodeResults carry the number.
"""

from __future__ import annotations

import re

from pacman_ros.nodes.names import SIM

RESET_SERVICE = f"/{SIM}/reset"  # the sim node's ~/reset in the root namespace
_ANSWER = re.compile(r"episode (\d+) started")


def reset_answer(episode: int) -> str:
    """The message of a successful reset that started ``episode``."""
    return f"episode {episode} started"


def started_episode(message: str) -> int:
    """The episode a successful reset's message names; ValueError for any other message."""
    match = _ANSWER.fullmatch(message)
    if match is None:
        raise ValueError(f"not the answer of a successful reset: {message!r}")
    return int(match.group(1))
