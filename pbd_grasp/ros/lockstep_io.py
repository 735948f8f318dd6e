"""The rclpy side of the 1 kHz lane shared by hand_sim, hybrid_controller and the bench/test peer
(the protocol itself is pbd_grasp.lane.lockstep).

rclpy's `SingleThreadedExecutor.spin_once` rebuilds, in Python, a wait set of every entity of the
node (subscriptions, timers, the parameter services, ...) and creates a timeout timer per call; it
runs one callback per call. With two or three lockstep messages per 1 ms tick that cost dominated the
loop here (~600-800 steps/s). `FastLane` waits on a fixed few subscriptions with one reusable rcl
wait set, takes every queued message itself and calls the subscription's own callback; all other
work of the node (timers, services, plans, status) stays with the executor, which is polled without
blocking every `slow_period_s`. The wait set and the take are rclpy internals (pbd_grasp.ros.rcl).

Waking a thread that blocked costs ~60-80 us on these VMs and a timed wake-up is often > 0.5 ms late
(a bare Python loop pacing 1 kHz with time.sleep: ~14 % of ticks > 0.5 ms late here, with a busy
wait ~2 %). So the lane busy-polls (take, sched_yield, take, ...) for up to `spin_s` before it
blocks: a reply that comes back within spin_s is taken without a wake-up. Measured with `pbd-grasp
bench loop`: lockstep ~1,600 -> ~2,600 steps/s at spin_s = 0.5 ms. Polling longer on two cores
starves Fast DDS's receive threads (1 ms or more in both processes: fewer steps, not more). Under
normal scheduling beside CPU-bound processes polling loses (see pbd_grasp.lane.lockstep.SpinGovernor):
the lane then blocks at once until polling is no longer preempted.

`StatePublisher` publishes the per-tick /hand/joint_states and /hand/tactile (and /clock every
`clock_every` ticks) as serialized bytes of pbd_grasp.infra.cdr templates (stamp = tick x 1 ms of
simulated time; rclpy's message conversion cost 3-4x more) and re-sends the last tick's state pair
unchanged. The lane's readers take bytes too: `decode` is their rclpy fallback for bytes of another
layout.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence

import rclpy
from pbd_grasp_msgs.msg import HandCommand, TactileArray
from rclpy.executors import ExternalShutdownException
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from pbd_grasp.infra import cdr
from pbd_grasp.lane.lockstep import PREEMPT_GAP_S, SLOW_PERIOD_S, SPIN_S, VIEWER_EVERY_TICKS, SpinGovernor, viewer_topic
from pbd_grasp.ros import rcl
from pbd_grasp.ros.qos import LOCKSTEP, VIEWER
from pbd_grasp.vocabulary import HAND_DOF_NAMES, JOINT_NAMES, NS_PER_S, PAD_NAMES, TICK_NS

_yield = os.sched_yield


class FastLane:
    """Serve a few subscriptions directly from an rcl wait set, the rest of the node by its executor.

    Args:
        subscriptions: rclpy Subscriptions (MessageOnly callbacks) of the 1 kHz path.
        executor: the executor holding the node; polled with `spin_once(timeout_sec=0)`.
        slow_period_s: the executor is polled at least this often while lockstep messages flow [s].
        spin_s: busy-poll window before blocking [s] (0 = block at once).
        logger: where the governor's decisions to stop polling are logged (None: nowhere).
        max_rounds: `drain` returns after this many rounds (0: when a round finds nothing). Nodes of
            one process answer each other at once (the middleware delivers within the process
            during publish), so their messages never run dry: the bound hands the loop back to the
            executor and the time-driven work between ticks.
    """

    def __init__(self, subscriptions: Sequence, executor, slow_period_s: float = SLOW_PERIOD_S,
                 spin_s: float = SPIN_S, logger=None, max_rounds: int = 0) -> None:
        if not subscriptions:
            raise ValueError("FastLane needs at least one subscription")
        self.spin_s = spin_s
        self.governor = SpinGovernor()
        self._logger = logger
        self._subs = tuple(subscriptions)
        self._executor = executor
        self._context = executor.context
        self._slow_period_s = slow_period_s
        self._wait_set = rcl.wait_set(len(self._subs), self._context)
        self._last_poll = 0.0
        self._max_rounds = max_rounds
        self.messages = 0  # lockstep messages handled so far

    def spin_once(self, timeout_s: float, paced: bool = False) -> int:
        """Handle the lockstep messages already queued, else wait up to timeout_s [s] for some;
        poll the executor when its turn is due. Returns the messages handled.

        Waiting for a message (paced False) the lane busy-polls first, for up to spin_s, then
        blocks, and polls the executor after the messages (that work overlaps the peer's). Pacing
        to a deadline timeout_s ahead (paced True) it polls the executor first, blocks and
        busy-polls the last spin_s, so that neither the wake-up nor the poll makes the deadline late.
        Taking before waiting saves a sleep when the next message is already there (the tactile
        right behind the joint states).
        """
        if paced:
            self._poll_executor()
        handled = self.drain()
        if not handled:
            now = time.perf_counter()
            deadline = now + timeout_s
            spin_s = min(self.spin_s, timeout_s) if self.governor.allows() else 0.0
            if paced:
                handled = self._block(timeout_s - spin_s)
            if not handled:
                handled = self._busy_poll(time.perf_counter() + spin_s if not paced else deadline)
            if not handled and not paced:
                handled = self._block(deadline - time.perf_counter())
        if not paced:
            self._poll_executor()
        self.messages += handled
        return handled

    def _busy_poll(self, until_s: float) -> int:
        """Take and handle messages, yielding the CPU in between, until some came or perf_counter()
        reaches until_s [s]; how many. The window is reported to the governor: preempted when a
        yield returned after more than PREEMPT_GAP_S (another task had the core meanwhile)."""
        handled = 0
        rounds = 0
        preempted = False
        clock = time.perf_counter
        now = clock()
        while not handled and now < until_s:
            _yield()
            after = clock()
            preempted = preempted or after - now > PREEMPT_GAP_S
            handled = self.drain()
            rounds += 1
            now = clock()
        if rounds:
            off_s = self.governor.record(preempted)
            if off_s and self._logger is not None:
                self._logger.info(f"busy-polling off for {off_s:g} s: other tasks keep taking the CPU "
                                  f"(backoff {self.governor.backoffs})", throttle_duration_sec=10.0)
        return handled

    def _block(self, timeout_s: float) -> int:
        """Wait up to timeout_s [s] on the wait set, then take what came; how many."""
        if timeout_s <= 0.0:
            return 0
        rcl.wait(self._wait_set, self._context, self._subs, timeout_s)
        if not self._context.ok():
            raise ExternalShutdownException()
        return self.drain()

    def _poll_executor(self) -> None:
        """One non-blocking executor round when slow_period_s has passed since the last one."""
        now = time.perf_counter()
        if now - self._last_poll >= self._slow_period_s:
            self._last_poll = now
            self._executor.spin_once(timeout_sec=0)

    def drain(self) -> int:
        """Take and handle queued messages, one per subscription per round (round robin: the
        arrival order of a state pair published as joint states, tactile, joint states, ...), until
        a round finds none (or after max_rounds); how many."""
        total = rounds = 0
        subs = self._subs
        while True:
            n = 0
            for sub in subs:
                taken = rcl.take(sub)
                if taken is not None:
                    sub.callback(taken[0])
                    n += 1
            total += n
            rounds += 1
            if not n or rounds == self._max_rounds:
                return total

    def spin(self, wait_s: Callable[[], float] | None = None) -> None:
        """Until shutdown: spin_once with wait_s() [s] (default slow_period_s) as the timeout."""
        while rclpy.ok(context=self._context):
            self.spin_once(self._slow_period_s if wait_s is None else wait_s())


class ViewerMirror:
    """Every `every`-th tick's bytes of a lane topic again on its viewer mirror
    (pbd_grasp.lane.lockstep.viewer_topic), only while something subscribes to the mirror.

    Args:
        node: the publishing node.
        msg_type: the topic's message type.
        topic: the lane topic (/hand/joint_states, ...).
        every: ticks between two mirrored messages.
    """

    def __init__(self, node, msg_type, topic: str, every: int = VIEWER_EVERY_TICKS) -> None:
        self.pub = node.create_publisher(msg_type, viewer_topic(topic), VIEWER)
        self.every = every

    def offer(self, tick: int, data: bytes) -> None:
        """Mirror tick's serialized message `data` if the tick is due and a viewer listens."""
        if tick % self.every == 0 and self.pub.get_subscription_count():
            self.pub.publish(data)


class StatePublisher:
    """hand_sim's per-tick output: /clock, /hand/joint_states (every hand joint) and /hand/tactile,
    and their viewer mirrors (`ViewerMirror`).

    Args:
        node: the publishing node.
        joint_names: JointState names, the order of `publish`'s positions.
        pad_names: TactileArray pad names, the order of `publish`'s forces.
    """

    def __init__(self, node, joint_names: Sequence[str] = JOINT_NAMES,
                 pad_names: Sequence[str] = PAD_NAMES) -> None:
        self.clock_pub = node.create_publisher(Clock, "clock", LOCKSTEP)
        self.js_pub = node.create_publisher(JointState, "hand/joint_states", LOCKSTEP)
        self.tac_pub = node.create_publisher(TactileArray, "hand/tactile", LOCKSTEP)
        self._mirrors = (ViewerMirror(node, Clock, "clock"), ViewerMirror(node, JointState, "hand/joint_states"),
                         ViewerMirror(node, TactileArray, "hand/tactile"))
        self._clock = cdr.clock()
        self._js = cdr.joint_state(joint_names)
        self._tac = cdr.tactile(pad_names)
        self._js_bytes = self._tac_bytes = b""
        self.tick = -1  # last published tick
        self.published_wall_s = 0.0  # perf_counter of the last (re-)send [s]
        self.clock_every = 1  # /clock with every this many ticks' state (0 = none)

    def publish(self, tick: int, positions_rad, tactile_n) -> None:
        """Publish tick's state: positions (len(joint_names),) [rad] and pad forces (len(pad_names),)
        [N], as numpy float64 arrays or sequences of floats; stamp = tick ms of simulated time."""
        stamp = divmod(tick * TICK_NS, NS_PER_S)
        self._js_bytes = self._js.pack(stamp, positions_rad)
        self._tac_bytes = self._tac.pack(stamp, (tick,), tactile_n)
        self.tick = tick
        self.republish()
        clock_bytes = self._clock.pack(stamp)
        if self.clock_every and tick % self.clock_every == 0:
            self.clock_pub.publish(clock_bytes)
        for mirror, data in zip(self._mirrors, (clock_bytes, self._js_bytes, self._tac_bytes)):
            mirror.offer(tick, data)

    def publish_state(self, state) -> None:
        """Publish a pbd_grasp.vocabulary.HandState (its tick, joint positions and pad forces)."""
        self.publish(state.tick, state.joint_positions_rad, state.tactile_n)

    def republish(self) -> None:
        """Send the last tick's state pair again (the controller answers a repeat again); the
        controller's pair first (it steps on the second), /clock (`publish`) after it."""
        self.js_pub.publish(self._js_bytes)
        self.tac_pub.publish(self._tac_bytes)
        self.published_wall_s = time.perf_counter()


def decode(data: bytes, msg_type):
    """The message of type msg_type in serialized `data` (rclpy's decoder), None if undecodable."""
    try:
        return deserialize_message(data, msg_type)
    except RuntimeError:  # rclpy's RMWError: "Fast CDR exception deserializing message"
        return None


def command_subscription(node, callback: Callable):
    """Subscribe `node` to /hand/effort_command as bytes: the controller's own layout is read by
    pbd_grasp.infra.cdr (a cdr.LaneCommand), any other by rclpy (a HandCommand: the same field names);
    callback(command) gets None for bytes that are no HandCommand."""
    codec = cdr.CommandCodec(HAND_DOF_NAMES)

    def read(data: bytes) -> None:
        callback(codec.unpack(data) or decode(data, HandCommand))

    return node.create_subscription(HandCommand, "hand/effort_command", read, LOCKSTEP, raw=True)
