"""Ending a dynamic grasp episode once its outcome is decided (an option; the paper's fixed 5-s episode
stays the default and is what every reproduction of the paper's figures runs).

The rules, judged every `every_ticks` ticks from the controller, the hand's sensors and the target's
speed (the simulator knows it):
- at rest (decision 'settled' when the closure force is within `band` of its set-point, else 'at
  rest'): after the first contact and the end of the force ramp, every actuated joint moves slower
  than `speed_rad_s` and the target slower than `object_speed_m_s` / `object_turn_rad_s`, for `hold_s`
  without a break: nothing moves, so the contacts, hence outcome and quality, stay as they are;
- blocked (decision 'at rest'): before any pad contact, the same stillness for `hold_s`: the fingers
  are stopped by something other than their pads (the palm's or a link's contact with the target, the
  table) under the constant closing command of that phase, which the controller keeps after its
  close timeout too, so nothing changes until the 5-s episode ends;
- hopeless: after the first contact every pad reads less than `contact_n` for `lost_s` (the object
  slipped out), or, before any contact, every finger's proximal joint is within `limit_margin_rad` of
  its limit (the fingers closed on nothing).
The simulator then evaluates the grasp at that moment, as it would at the end. A grasp at rest that
is not force closure there is confirmed first (`confirm_speed_rad_s`): it is decided only once every
joint has also been slower than that for `hold_s`, because such grasps, still creeping, often close
later (over the 1,377 rice-box approaches, 20 of the 24 disagreements with the 5-s episode were
'failed' decided at rest that became force closure); force-closure grasps are decided at once.
"""
from __future__ import annotations

from dataclasses import dataclass

from pbd_grasp.vocabulary import FAILED, FORCE_CLOSURE, HOLDING, SETTLED

DECIDED_SETTLED = SETTLED
DECIDED_AT_REST = "at rest"
DECIDED_HOPELESS = "hopeless"
_AFTER_RAMP = (HOLDING, SETTLED, FAILED)


@dataclass(frozen=True)
class EarlyStop:
    """The rules' thresholds (module docstring). band [fraction of the set-point] (0.1: the
    controller's own settle tolerance; its P force loop holds ~5 % below the set-point); speed_rad_s
    [rad/s]; object_speed_m_s [m/s]; object_turn_rad_s [rad/s]; hold_s, lost_s [s]; contact_n [N];
    limit_margin_rad [rad]; every_ticks: the rules are judged every this many ticks (a judgement
    costs a few microseconds; 10 ms is fine enough); confirm_speed_rad_s [rad/s]: the joints' speed
    bound that confirms a grasp at rest which is not force closure (0, or >= speed_rad_s: no
    confirmation, nor the evaluation it costs)."""

    band: float = 0.1
    speed_rad_s: float = 0.01
    object_speed_m_s: float = 0.001
    object_turn_rad_s: float = 0.01
    hold_s: float = 0.2
    contact_n: float = 0.05
    lost_s: float = 0.3
    limit_margin_rad: float = 0.01
    every_ticks: int = 10
    confirm_speed_rad_s: float = 0.003

    def judge(self) -> EarlyStopJudge:
        """A fresh judge for one episode."""
        return EarlyStopJudge(self)


# The rules a sweep can name (`pbd-grasp learn --early-stop [NAME]`), measured against the 5-s episode
# over the 1,377 rice-box approaches (`pbd-grasp bench stopping`, fingertip / wrap): 'default' gives
# the same outcome in 99.2 / 99.3 % and simulates 3.2-3.25 s per episode; 'fast' (no confirmation)
# 97.8 / 98.1 % and 2.7-2.8 s; 'strict' (every grasp at rest held with joints slower than 0.003 rad/s)
# 99.5 / 99.5 % and 3.7-3.8 s.
NAMED_RULES = {"default": EarlyStop(), "fast": EarlyStop(confirm_speed_rad_s=0.0),
               "strict": EarlyStop(speed_rad_s=0.003)}


class EarlyStopJudge:
    """Applies EarlyStop to one episode (`update`); `decision` and `decided_at_s` once decided."""

    def __init__(self, rules: EarlyStop) -> None:
        self.rules = rules
        self._rest_since: float | None = None  # at rest under speed_rad_s since
        self._slow_since: float | None = None  # ... and under confirm_speed_rad_s since
        self._confirming = False  # at rest once and not force closure: waits for the slower stillness
        self._confirms = 0.0 < rules.confirm_speed_rad_s < rules.speed_rad_s
        self._lost_since: float | None = None
        self.decision = ""
        self.decided_at_s: float | None = None
        self.outcome = None  # the simulator's evaluation the decision was taken on, if it took one

    def update(self, time_s: float, controller, state, sim) -> str:
        """'' while undecided, else the decision (kept from then on).

        controller: the LawRunner (pbd_grasp.control.runner) after this tick's update; state: the HandState it was
        given; sim: the HandSimulator (the target's speed, the joints' limit).
        """
        if self.decision:
            return self.decision
        r = self.rules
        if controller.contact_time_s is None:
            q = state.q_rad.tolist()
            if min(q[1], q[2], q[3]) >= sim.proximal_limit_rad - r.limit_margin_rad:
                return self._decide(DECIDED_HOPELESS, time_s)
            return self._decide(DECIDED_AT_REST, time_s) if self._rest_decided(time_s, state, sim) else ""
        if max(state.tactile_n.tolist()) < r.contact_n:
            self._lost_since = time_s if self._lost_since is None else self._lost_since
            if time_s - self._lost_since >= r.lost_s:
                return self._decide(DECIDED_HOPELESS, time_s)
        else:
            self._lost_since = None
        if controller.phase not in _AFTER_RAMP:
            self._rest_since = self._slow_since = None
        elif self._rest_decided(time_s, state, sim):
            target = controller.force_setpoint_n
            on_target = abs(controller.grasp_force_n - target) <= r.band * target
            return self._decide(DECIDED_SETTLED if on_target else DECIDED_AT_REST, time_s)
        return ""

    def _rest_decided(self, time_s: float, state, sim) -> bool:
        """The at-rest rules' verdict now: still for hold_s and, unless the grasp is force closure
        (evaluated once, when first still), also slower than confirm_speed_rad_s for hold_s."""
        held, slow = self._held_still(time_s, state, sim)
        if not held or (self._confirming and not slow):
            return False
        if slow or not self._confirms:
            return True
        outcome = sim.evaluate()
        if outcome.outcome == FORCE_CLOSURE:
            self.outcome = outcome
            return True
        self._confirming = True
        return False

    def _held_still(self, time_s: float, state, sim) -> tuple[bool, bool]:
        """(At rest now and at every judgement of the last hold_s, the same with every joint also
        slower than confirm_speed_rad_s.)"""
        r = self.rules
        fastest = max(abs(v) for v in state.qd_rad_s.tolist())
        linear, angular = sim.target_speed()
        if fastest >= r.speed_rad_s or linear >= r.object_speed_m_s or angular >= r.object_turn_rad_s:
            self._rest_since = self._slow_since = None
            return False, False
        self._rest_since = time_s if self._rest_since is None else self._rest_since
        if fastest < r.confirm_speed_rad_s:
            self._slow_since = time_s if self._slow_since is None else self._slow_since
        else:
            self._slow_since = None
        slow = self._slow_since is not None and time_s - self._slow_since >= r.hold_s
        return time_s - self._rest_since >= r.hold_s, slow

    def _decide(self, decision: str, time_s: float) -> str:
        self.decision, self.decided_at_s = decision, time_s
        return decision
