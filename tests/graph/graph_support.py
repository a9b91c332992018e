"""The graph harness's names for the files that still import them from here: tests/robot/,
tests/support/hosts.py, tests/support/network_faults.py and tests/test_base_install.py (left as they are by
the move of the harness to harness/graph.py, which bench/ drives too). Import harness.graph instead."""

from __future__ import annotations

from harness.graph import REPO, Graph, Probe, wait_until

__all__ = ["REPO", "Graph", "Probe", "wait_until"]
