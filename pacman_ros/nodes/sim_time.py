"""Time in the graph: stamps that honour ``use_sim_time``, status timers on the steady clock, the sim's /clock.

In lock step the sim is the clock: it publishes /clock (rosgraph_msgs/Clock), the simulated time of its
environment (env steps since it started times the env's control step), and with ``use_sim_time: true``
every node's ROS clock follows it (rclpy's TimeSource), so the stamps on observations, actions, selections
and episode results are simulated time. In real time, or without ``use_sim_time``, they are wall time.
Status reports and start-up polls are about the process, not the simulation: they run on the steady clock
either way (a ROS timer on simulated time would fire 20 times per simulated second, or never while the
sim waits).
"""

from __future__ import annotations

from collections.abc import Callable

from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType, ROSClock
from rclpy.node import Node
from rclpy.timer import Timer
from rosgraph_msgs.msg import Clock as ClockMsg

from pacman_ros.nodes.qos import CLOCK_TOPIC, create_graph_publisher
from pacman_ros.nodes.wire import wall_stamp

USE_SIM_TIME = "use_sim_time"  # declared by rclpy itself on every node


def steady_timer(node: Node, period_s: float, callback: Callable[[], None]) -> Timer:
    """A timer of the process (status, polls) that keeps its period whatever clock the node's ROS time follows."""
    return node.create_timer(period_s, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def uses_sim_time(node: Node) -> bool:
    """Whether the node's ``use_sim_time`` parameter is true."""
    return bool(node.get_parameter(USE_SIM_TIME).value)


class Stamper:
    """Header stamps from the node's ROS clock: simulated time while ``use_sim_time`` is on, else the wall clock
    (then through ``wall_stamp``, which is cheaper than rclpy's clock on the control path)."""

    def __init__(self, node: Node) -> None:
        clock = node.get_clock()
        self._clock = clock if isinstance(clock, ROSClock) else None  # a node's clock is a ROSClock

    def stamp(self, stamp: Time) -> None:
        stamp.sec, stamp.nanosec = self.now()

    def now(self) -> tuple[int, int]:
        """A stamp's seconds and nanoseconds now (also for a message written as bytes, nodes/cdr.py)."""
        if self._clock is not None and self._clock.ros_time_is_active:
            return divmod(self._clock.now().nanoseconds, 1_000_000_000)
        return wall_stamp()


class SimClock:
    """The lock-step sim's simulated time: ``dt_s`` per env step, published on /clock when it moves on."""

    def __init__(self, node: Node, dt_s: float) -> None:
        self._dt_ns = round(dt_s * 1e9)
        self._publisher = create_graph_publisher(node, ClockMsg, CLOCK_TOPIC)
        self._msg = ClockMsg()
        self._published_steps = -1

    def nanoseconds(self, steps: int) -> int:
        """Simulated time after ``steps`` env steps since the sim started."""
        return steps * self._dt_ns

    def publish(self, steps: int) -> None:
        """/clock at ``steps`` env steps (nothing when it has not moved since the last one)."""
        if steps == self._published_steps:
            return
        self._published_steps = steps
        self.stamp(self._msg.clock, steps)
        self._publisher.publish(self._msg)

    def stamp(self, stamp: Time, steps: int) -> None:
        stamp.sec, stamp.nanosec = divmod(self.nanoseconds(steps), 1_000_000_000)
