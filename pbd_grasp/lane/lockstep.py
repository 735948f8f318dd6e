"""The lockstep protocol of the 1 kHz lane, free of ROS and of the simulator (a clock is passed in).

One grasp episode between hand_sim and hybrid_controller:
1. hand_sim publishes the state of tick k: /hand/joint_states and /hand/tactile, both stamped
   k x 1 ms of simulated time (TactileArray also carries k);
2. the controller pairs the two halves by stamp (`StatePairing`), steps its law on the pair and
   answers /hand/effort_command for tick k; a state it has answered already (a re-send) is answered
   again, a pair older than the last one is ignored, a stamp outside the episode is a protocol error;
3. hand_sim (`Pacer`) steps the simulator only on the command of tick k, then publishes tick k + 1:
   in lockstep at once, in real time at its due wall time (first command + k ms; late ticks are
   caught up, never skipped). While a command is missing the state is re-sent every resend_s; after
   tick_timeout_s hand_sim steps on the last command and counts a timeout; no first command within
   start_timeout_s ends the episode.
Every wait is bounded, so a lost, late or bogus message costs a re-send or a counted timeout, never
a hang. The nodes (pbd_grasp.nodes.hand_sim, pbd_grasp.nodes.hybrid_controller) only move messages
in and out of these classes.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from pbd_grasp.vocabulary import TICK_NS, TICK_S

# Busy-poll window of the 1 kHz nodes before they block (pbd_grasp.ros.lockstep_io) [s].
SPIN_S = 0.0005
# SCHED_FIFO priority of the 1 kHz nodes (pbd_grasp.lane.realtime; 0 = normal scheduling).
RT_PRIORITY = 0
# The executor of a 1 kHz node is polled at least this often while lockstep messages flow [s].
SLOW_PERIOD_S = 0.01
# Rounds of a FastLane drain when the lane's nodes share a process (they answer each other at once).
COMPOSED_ROUNDS = 8
# Real time: a command later than this after its state's due time counts as late [s].
LATE_S = 0.0005
# A state more than this many ticks ahead of the last one answered is not of this episode.
MAX_TICK_JUMP = 100

# A busy-poll round (sched_yield + take) longer than this means another task had the CPU [s].
PREEMPT_GAP_S = 0.0005


class SpinGovernor:
    """Whether the lane may busy-poll now: only while polling is not fighting other tasks for the CPU.

    Under normal scheduling a busy-polling node and a CPU-bound process share a core by turns of
    milliseconds: each sched_yield hands the core to the other process for its time slice, the
    reply waits and the node has spent its share, so the scheduler no longer favours it when the
    reply wakes it. Measured with `pbd-grasp bench loop --loads loaded`: lockstep 307 steps/s
    polling 0.5 ms, 1,242 blocking at once. The lane reports each busy-poll window (`record`:
    preempted when a yield returned after more than PREEMPT_GAP_S); when more than `share` of the
    last `windows` windows were preempted, polling is off for `backoff_s`, doubled after each
    further such judgement up to `max_backoff_s` and halved after each that passes (a probe
    between two turns of the competing processes can pass by chance).
    SCHED_FIFO threads are not preempted by normal processes, so they keep polling.

    Args:
        clock: seconds, monotonic (time.perf_counter in the node, a fake clock in tests).
        windows: windows judged together.
        share: preempted fraction of them above which polling stops.
        backoff_s: how long it then stays off the first time [s].
        max_backoff_s: the longest it stays off [s].
    """

    def __init__(self, clock: Callable[[], float] = time.perf_counter, windows: int = 10,
                 share: float = 0.25, backoff_s: float = 1.0, max_backoff_s: float = 16.0) -> None:
        self.clock = clock
        self.windows = windows
        self.share = share
        self.backoff_s = backoff_s
        self.max_backoff_s = max_backoff_s
        self.backoffs = 0  # times polling was turned off
        self._next_backoff_s = backoff_s
        self._judged = self._preempted = 0
        self._off_until = float("-inf")

    def allows(self) -> bool:
        """May the lane busy-poll now."""
        return self.clock() >= self._off_until

    def record(self, preempted: bool) -> float:
        """One busy-poll window ended; `preempted`: one of its yields took > PREEMPT_GAP_S.
        Returns how long polling is now off [s] (0.0: not turned off by this window)."""
        self._judged += 1
        self._preempted += preempted
        if self._judged < self.windows:
            return 0.0
        off_s = 0.0
        if self._preempted > self.share * self._judged:
            off_s = self._next_backoff_s
            self._off_until = self.clock() + off_s
            self._next_backoff_s = min(2.0 * off_s, self.max_backoff_s)
            self.backoffs += 1
        else:
            self._next_backoff_s = max(0.5 * self._next_backoff_s, self.backoff_s)
        self._judged = self._preempted = 0
        return off_s


# Viewers (foxglove_bridge) read the 1 kHz lane topics from mirrors: every VIEWER_EVERY_TICKS-th
# tick's message again on /viewer<topic>, published only while something subscribes to the mirror.
# A reader of the lane topics themselves costs the lane's writers a delivery per message and its own
# process a middleware wake-up per message (2,000-3,000 a second) on the lane's cores.
VIEWER_EVERY_TICKS = 33  # ~30 Hz of simulated time
MIRRORED_TOPICS = ("/hand/joint_states", "/hand/tactile", "/clock", "/hand/effort_command")
VIEWER_PREFIX = "/viewer"
VIEWER_TOPICS = VIEWER_PREFIX + "/.*"  # a whole-name regex of every mirror (the recorder leaves them out)


def viewer_topic(topic: str) -> str:
    """The viewers' mirror of a 1 kHz lane topic: /hand/joint_states -> /viewer/hand/joint_states; a
    relative name stays relative (hand/joint_states -> viewer/hand/joint_states: under the node's namespace)."""
    return VIEWER_PREFIX + topic if topic.startswith("/") else f"{VIEWER_PREFIX[1:]}/{topic}"


# What `Pacer.poll` and `Pacer.stepped` ask the node to do.
NOTHING = "nothing"
PUBLISH = "publish"  # publish the state of the current tick
RESEND = "resend"  # send the current tick's state again (its command is missing)
TIMEOUT = "timeout"  # step on the last command (counted), then `stepped`
START_TIMEOUT = "start_timeout"  # no first command: end the episode as failed
LOST = "lost"  # no command at all for controller_lost_s: the controller stopped answering; end the episode
FINISHED = "finished"  # the last tick was stepped: evaluate
HOLD = "hold"  # real time, ahead of the wall clock: the state is released later by `poll`


@dataclass
class PacerSettings:
    """hand_sim's protocol times [s]: a re-send must come before the timeout (resend_s < tick_timeout_s)."""

    start_timeout_s: float = 10.0
    tick_timeout_s: float = 0.05
    resend_s: float = 0.02
    realtime: bool = False
    # No command of the episode at all this long (wall time) after the last one: the controller is lost.
    # ros2_control's controller manager does the same with its hardware's read/write deadlines.
    controller_lost_s: float = 1.0

    def __post_init__(self) -> None:
        for name in ("start_timeout_s", "tick_timeout_s", "resend_s", "controller_lost_s"):
            value = getattr(self, name)
            if not 0.0 < value < float("inf"):
                raise ValueError(f"{name} must be > 0 [s], got {value}")
        if self.resend_s >= self.tick_timeout_s:
            raise ValueError(f"resend_s ({self.resend_s} s) must be shorter than tick_timeout_s "
                             f"({self.tick_timeout_s} s): a lost state is re-sent before its tick times out")
        if self.controller_lost_s <= self.tick_timeout_s:
            raise ValueError(f"controller_lost_s ({self.controller_lost_s} s) must be longer than tick_timeout_s "
                             f"({self.tick_timeout_s} s): a tick times out before the controller counts as lost")


class Pacer:
    """hand_sim's side of the protocol for one episode at a time.

    Args:
        settings: the protocol times.
        clock: monotonic clock [s] (default time.perf_counter; tests pass a fake).
    Counters of the episode: timeouts, resends, late_ticks (real time), stale_commands (older tick or
    another plan: normal after a re-send), future_commands (a tick not reached yet: protocol error).
    """

    def __init__(self, settings: PacerSettings, clock: Callable[[], float] = time.perf_counter) -> None:
        self.settings = settings
        self.clock = clock
        self._begin(0)
        self.active = False

    def _begin(self, n_ticks: int) -> None:
        self.active = True
        self.n_ticks = n_ticks
        self.tick = 0
        self.started = False
        self.timeouts = self.resends = self.late_ticks = 0
        self.stale_commands = self.future_commands = 0
        self._episode_start = self.clock()
        self._origin = 0.0
        self._release: float | None = None
        self._tick_sent = self._last_send = self._last_command = self._episode_start

    def begin(self, n_ticks: int) -> str:
        """Start an episode of n_ticks >= 1 ticks at tick 0; returns PUBLISH (tick 0's state)."""
        if n_ticks < 1:
            raise ValueError(f"an episode needs at least one tick, got {n_ticks}")
        self._begin(n_ticks)
        return PUBLISH

    def end(self) -> None:
        """The episode is over (finished, failed or aborted): nothing more to pace."""
        self.active = False
        self._release = None

    def sent(self) -> None:
        """The node published the current tick's state now (first time)."""
        self._tick_sent = self._last_send = self.clock()

    def command(self, tick: int) -> bool:
        """A command for `tick` of this episode's plan arrived: True when it is the current tick's
        (the node steps the simulator with it, then calls `stepped`); others are counted."""
        if not self.active or tick < self.tick:
            self.stale_commands += 1
            return False
        if tick > self.tick or self._release is not None:  # for a state not published yet
            self.future_commands += 1
            return False
        now = self.clock()
        self._last_command = now
        if not self.started:
            self.started = True
            self._origin = now
        elif self.settings.realtime and now - self.due_s(self.tick) > LATE_S:
            self.late_ticks += 1
        return True

    def foreign_command(self) -> None:
        """A command of another plan arrived (counted as stale)."""
        self.stale_commands += 1

    def due_s(self, tick: int) -> float:
        """Real time: the clock time [s] at which the state of `tick` is due."""
        return self._origin + tick * TICK_S

    def stepped(self) -> str:
        """The node stepped the current tick: FINISHED after the last one, else PUBLISH the next state
        now, or HOLD it (real time, ahead of the wall clock) until `poll` releases it."""
        self.tick += 1
        if self.tick >= self.n_ticks:
            return FINISHED
        if self.settings.realtime and self.started and self.due_s(self.tick) > self.clock():
            self._release = self.due_s(self.tick)
            return HOLD
        return PUBLISH

    def poll(self) -> str:
        """The time-driven part, after every wake-up: PUBLISH a held real-time state that is due,
        RESEND the current state while its command is missing (every resend_s), TIMEOUT after
        tick_timeout_s without it (step on the last command), LOST after controller_lost_s without any
        command of the episode (the controller stopped answering: stepping on its last command would
        report a grasp it never made), START_TIMEOUT without a first command within start_timeout_s;
        NOTHING otherwise."""
        if not self.active:
            return NOTHING
        now = self.clock()
        s = self.settings
        if self._release is not None:
            if now < self._release:
                return NOTHING
            self._release = None
            return PUBLISH
        if not self.started:
            if now - self._episode_start > s.start_timeout_s:
                return START_TIMEOUT
        elif now - self._last_command > s.controller_lost_s:
            return LOST
        elif now - self._tick_sent > s.tick_timeout_s:
            self.timeouts += 1
            return TIMEOUT
        if now - self._last_send > s.resend_s:
            self.resends += 1
            self._last_send = now
            return RESEND
        return NOTHING

    @property
    def holding(self) -> bool:
        """Real time: the next state is held until its due time (the node paces to it)."""
        return self._release is not None

    def wait_s(self, longest_s: float = SLOW_PERIOD_S) -> float:
        """How long the node may wait for a message before `poll` has work [s] (<= longest_s)."""
        if not self.active:
            return longest_s
        now = self.clock()
        if self._release is not None:
            return min(max(self._release - now, 0.0), longest_s)
        return min(max(self._last_send + self.settings.resend_s - now, 0.0), longest_s)


# What `StatePairing.joints` / `.tactile` tell the controller to do.
STEP = "step"  # a new complete pair: step the law on `pair`, answer its tick
REANSWER = "reanswer"  # the pair answered last came again (a re-send): answer it again
WAIT = "wait"  # half a pair, or one older than the last answered: nothing to do
REJECT = "reject"  # not a state of this episode (protocol error, counted in `rejected`)


class StatePairing:
    """The controller's side: pair the two halves of each tick's state by stamp.

    Halves are kept in `slots` slots by tick, so a pair completes whatever order its halves (and
    their neighbours') arrive in. A stamp more than MAX_TICK_JUMP ticks ahead of the last answered
    one, beyond the episode's last tick, or a TactileArray whose tick disagrees with its stamp, is
    rejected (counted in `rejected`, reason in `last_rejection`) and never becomes the reference,
    so one bogus sample cannot make the controller ignore the real ones.

    After STEP, `q` (4 floats) [rad], `tactile` (3 floats) [N], `tick` and `stamp_ns` [ns] hold the pair.
    """

    def __init__(self, slots: int = 8) -> None:
        self._slots = slots
        self.reset(0)

    def reset(self, n_ticks: int) -> None:
        """A new episode of n_ticks ticks (0 = unknown length); the counts start again."""
        self.n_ticks = n_ticks
        self.rejected = 0
        self.last_rejection = ""
        self._js_ns = [-1] * self._slots
        self._js_q: list[tuple] = [()] * self._slots
        self._tac_ns = [-1] * self._slots
        self._tac_f: list[tuple] = [()] * self._slots
        self._tac_tick = [0] * self._slots
        self.done_ns = -1  # stamp of the last pair stepped [ns]
        self.q: tuple = (0.0, 0.0, 0.0, 0.0)
        self.tactile: tuple = (0.0, 0.0, 0.0)
        self.tick = 0
        self.stamp_ns = -1

    def _reject(self, reason: str) -> str:
        self.rejected += 1
        self.last_rejection = reason
        return REJECT

    def _plausible(self, stamp_ns: int) -> str:
        """'' when `stamp_ns` can be a state of this episode, else why not."""
        tick, remainder = divmod(stamp_ns, TICK_NS)
        if stamp_ns < 0 or remainder:
            return f"stamp {stamp_ns} ns is not a whole tick of simulated time"
        if self.n_ticks and tick >= self.n_ticks:
            return f"tick {tick} is beyond the episode's {self.n_ticks} ticks"
        if self.done_ns >= 0 and tick - self.done_ns // TICK_NS > MAX_TICK_JUMP:
            return f"tick {tick} jumps more than {MAX_TICK_JUMP} ticks past {self.done_ns // TICK_NS}"
        return ""

    def joints(self, stamp_ns: int, q) -> str:
        """The joint-state half of a tick: q = (spread, f1, f2, f3) [rad]."""
        why = self._plausible(stamp_ns)
        if why:
            return self._reject(f"/hand/joint_states: {why}")
        slot = stamp_ns // TICK_NS % self._slots
        self._js_ns[slot] = stamp_ns
        self._js_q[slot] = q
        return self._complete(slot, stamp_ns) if self._tac_ns[slot] == stamp_ns else WAIT

    def tactile_half(self, stamp_ns: int, tick: int, forces) -> str:
        """The tactile half of a tick: its tick number and the 3 pad forces [N]."""
        why = self._plausible(stamp_ns)
        if not why and tick * TICK_NS != stamp_ns:
            why = f"tick {tick} does not match its stamp {stamp_ns} ns"
        if why:
            return self._reject(f"/hand/tactile: {why}")
        slot = stamp_ns // TICK_NS % self._slots
        self._tac_ns[slot] = stamp_ns
        self._tac_f[slot] = forces
        self._tac_tick[slot] = tick
        return self._complete(slot, stamp_ns) if self._js_ns[slot] == stamp_ns else WAIT

    def _complete(self, slot: int, stamp_ns: int) -> str:
        if stamp_ns <= self.done_ns:
            return REANSWER if stamp_ns == self.done_ns else WAIT
        self.done_ns = self.stamp_ns = stamp_ns
        self.q = self._js_q[slot]
        self.tactile = self._tac_f[slot]
        self.tick = self._tac_tick[slot]
        return STEP
