"""hand_sim's /scene/markers without rclpy: when the next message is due and what it holds.

Due every 1 / markers_rate_hz of simulated time during an episode (MarkerClock), on every request (an
episode's start and end, a controller phase change, a scene change) and once every IDLE_MARKERS_S of
wall time while idle; in real time never while the held state's release is nearer than
MARKER_BUDGET_S. Each message holds the whole scene (pbd_grasp.viz.markers.SceneMarkers: table,
objects, hand links; the contacts while they belong to the simulator's state), the current plan's
markers, and deletes what is gone (MarkerStream); it is encoded as CDR bytes (pbd_grasp.viz.cdr).
"""
from __future__ import annotations

import time
from collections.abc import Callable

from pbd_grasp.lane.lockstep import Pacer
from pbd_grasp.viz.cdr import encode_marker_array
from pbd_grasp.viz.markers import MarkerClock, MarkerStream, SceneMarkers
from pbd_grasp.vocabulary import TICK_NS

MARKER_BUDGET_S = 0.001  # real time: markers only while the held state's release is this far off [s]
IDLE_MARKERS_S = 1.0  # while idle the scene is re-sent this often (a viewer that joins sees it) [s]


class SceneFeed:
    """The marker messages of one simulator's scene (model: its mujoco.MjModel)."""

    def __init__(self, model, rate_hz: float) -> None:
        self._scene = SceneMarkers(model)
        self._stream = MarkerStream()
        self.clock = MarkerClock(rate_hz)
        self._plan: list = []  # the current plan's approach and believed pose
        self._contacts_valid = False  # the simulator's contact list belongs to its current state
        self.cost_s = [0, 0.0, 0.0]  # marker messages, their total and largest build time [s]
        self._wall_s = 0.0  # time.monotonic() of the last markers [s]
        self._start = 0.0  # time.perf_counter() when the message being sent was begun [s]
        self.clock.request()

    def set_rate(self, rate_hz: float, tick: int) -> None:
        self.clock = MarkerClock(rate_hz)
        self.clock.restart(tick)

    def scene_changed(self, model, plan_markers: list | None = None, contacts_valid: bool = False) -> None:
        """The scene (or the plan) changed: markers are due at once; a new model gets new markers."""
        if self._scene.model is not model:
            self._scene = SceneMarkers(model)
        if plan_markers is not None:
            self._plan = plan_markers
        self._contacts_valid = contacts_valid
        self.clock.request()

    def message(self, data, tick: int, running: bool, pacer: Pacer, listeners: Callable[[], int]) -> bytes | None:
        """The CDR bytes of the markers of `data` (mujoco.MjData) at `tick` when due and allowed (call
        `sent` once published), else None. Nobody listens (`listeners()` 0): the periodic markers of
        `tick` are skipped, a request stays pending. Real time (pacer): not while the held state's
        release is nearer than MARKER_BUDGET_S (then at the next chance)."""
        idle_due = not running and self.clock.period_ticks and \
            time.monotonic() - self._wall_s >= IDLE_MARKERS_S
        if not (self.clock.due(tick) or idle_due):
            return None
        if not listeners():
            self.clock.skip(tick)
            return None
        if running and pacer.settings.realtime and not (pacer.holding and pacer.wait_s() > MARKER_BUDGET_S):
            return None
        self._start = time.perf_counter()
        stamp = tick * TICK_NS
        markers = self._scene.markers(data, stamp)
        if running or self._contacts_valid:
            markers += self._scene.contacts(data, stamp)
        for m in self._plan:
            m.stamp_ns = stamp
        return encode_marker_array(self._stream.update(markers + self._plan))

    def sent(self, tick: int) -> None:
        """The message built for `tick` went out (its build and publish time is counted)."""
        self.clock.sent(tick)
        self._wall_s = time.monotonic()
        cost = self.cost_s
        spent = time.perf_counter() - self._start
        cost[0], cost[1], cost[2] = cost[0] + 1, cost[1] + spent, max(cost[2], spent)

    def diagnostics(self) -> list[tuple[str, object]]:
        """Key-value pairs of /diagnostics: messages sent, mean and largest build time [ms]."""
        cost = self.cost_s
        return [("marker_messages", cost[0]),
                ("marker_build_mean_ms", round(1e3 * cost[1] / max(cost[0], 1), 3)),
                ("marker_build_max_ms", round(1e3 * cost[2], 3))]
