"""Opening the committee directory a node is configured with, failing as a configuration error."""

from __future__ import annotations

from rclpy.node import Node

from pacman_ros.committee.manifest import Manifest, ManifestError, load_manifest
from pacman_ros.nodes.parameters import declare
from pacman_ros.nodes.runner import ConfigurationError
from pacman_ros.tasks.family import DescriptorError, TaskFamily
from pacman_ros.tasks.registry import get_family


def declare_committee(node: Node) -> tuple[str, Manifest, TaskFamily]:
    """Declare the read-only ``committee`` parameter every committee node has, and open that committee."""
    directory = declare(
        node, "committee", "", "Committee directory (committee.yaml plus one checkpoint per member).", read_only=True
    )
    return (directory, *open_committee(directory))


def open_committee(directory: str) -> tuple[Manifest, TaskFamily]:
    """The committee manifest and its task family, or ConfigurationError saying what is wrong."""
    if not directory:
        raise ConfigurationError(
            "parameter 'committee' is empty: expected a committee directory (holding committee.yaml)"
        )
    try:
        manifest = load_manifest(directory)
        return manifest, get_family(manifest.family)
    except (ManifestError, DescriptorError) as err:
        raise ConfigurationError(str(err)) from None
