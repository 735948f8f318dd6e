"""The lockstep protocol of the 1 kHz lane (pbd_grasp.lane.lockstep) on a fake clock: re-sends come before
timeouts, real time releases each tick at its due time, bogus stamps and commands are counted and
recovered from, never a hang."""
import pytest

from pbd_grasp.lane import lockstep as ls
from pbd_grasp.parameters.hand_sim import SCHEMA
from pbd_grasp.vocabulary import TICK_NS


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t

    def advance(self, dt):
        self.t += dt


def shipped() -> ls.PacerSettings:
    """The protocol times of config/hand_sim.yaml."""
    p = SCHEMA.load()
    return ls.PacerSettings(p["start_timeout_s"], p["tick_timeout_s"], p["resend_s"], p["realtime"],
                            p["controller_lost_s"])


def started(settings=None, n_ticks=100):
    clock = Clock()
    pacer = ls.Pacer(settings or shipped(), clock)
    assert pacer.begin(n_ticks) == ls.PUBLISH
    pacer.sent()
    return pacer, clock


def polls(pacer, clock, seconds, step=0.001):
    """The actions poll() returns while the clock advances `seconds` in `step`s (up to the first one
    that needs the node to step or end the episode)."""
    out = []
    for _ in range(int(round(seconds / step))):
        clock.advance(step)
        action = pacer.poll()
        if action != ls.NOTHING:
            out.append((round(clock.t - 100.0, 3), action))
        if action in (ls.TIMEOUT, ls.START_TIMEOUT, ls.LOST):
            break
    return out


def test_the_shipped_configuration_resends_a_lost_state_before_its_tick_times_out():
    pacer, clock = started()
    assert pacer.command(0) and pacer.stepped() == ls.PUBLISH
    pacer.sent()  # tick 1 goes out; its state (or its command) is lost
    actions = polls(pacer, clock, 0.045)
    assert [a for _, a in actions] == [ls.RESEND, ls.RESEND] and pacer.timeouts == 0
    assert pacer.command(1)  # the re-send is answered: no timeout was counted
    assert pacer.stepped() == ls.PUBLISH and pacer.tick == 2 and pacer.timeouts == 0


def test_a_tick_without_its_command_times_out_once_and_steps_on():
    pacer, clock = started()
    assert pacer.command(0) and pacer.stepped() == ls.PUBLISH
    pacer.sent()
    actions = polls(pacer, clock, 0.1)
    assert [a for _, a in actions] == [ls.RESEND, ls.RESEND, ls.TIMEOUT] and pacer.timeouts == 1
    assert actions[-1][0] == pytest.approx(0.05, abs=0.0015)  # tick_timeout_s after the state went out
    assert pacer.stepped() == ls.PUBLISH and pacer.tick == 2


def test_no_first_command_ends_the_episode_and_a_resend_must_come_before_the_timeout():
    pacer, clock = started(ls.PacerSettings(start_timeout_s=0.1))
    actions = polls(pacer, clock, 0.15)
    assert actions[-1][1] == ls.START_TIMEOUT and actions.count((actions[0][0], ls.RESEND)) == 1
    with pytest.raises(ValueError, match="resend_s .* must be shorter than tick_timeout_s"):
        ls.PacerSettings(tick_timeout_s=0.05, resend_s=0.05)


def test_a_controller_that_stops_answering_is_lost_after_controller_lost_s_not_stepped_on_forever():
    """The controller SIGKILLed mid-episode: hand_sim stepped on its last command every tick_timeout_s and
    reported the dead controller's grasp 113 s later; now the episode ends controller_lost_s after the last
    command."""
    pacer, clock = started()
    for tick in range(3):
        assert pacer.command(tick) and pacer.stepped() == ls.PUBLISH
        pacer.sent()
    actions = []
    while not actions or actions[-1][1] == ls.TIMEOUT:  # the node steps on the last command, sends the next state
        actions += polls(pacer, clock, 2.0)
        if actions[-1][1] == ls.TIMEOUT:
            assert pacer.stepped() == ls.PUBLISH
            pacer.sent()
    assert actions[-1][1] == ls.LOST and actions[-1][0] == pytest.approx(1.0, abs=0.002)
    assert pacer.timeouts == 19, "tick_timeout_s = 0.05: 19 ticks stepped on the last command, then lost"
    with pytest.raises(ValueError, match="controller_lost_s .* must be longer than tick_timeout_s"):
        ls.PacerSettings(tick_timeout_s=0.05, controller_lost_s=0.05)


def test_stale_foreign_and_future_commands_are_counted_not_stepped():
    pacer, clock = started()
    assert pacer.command(0) and pacer.stepped() == ls.PUBLISH
    pacer.sent()
    assert not pacer.command(0)  # the answer to a re-send of tick 0: stale
    assert not pacer.command(7)  # a tick not published yet: a protocol error
    pacer.foreign_command()
    assert (pacer.stale_commands, pacer.future_commands, pacer.tick) == (2, 1, 1)
    assert pacer.command(1) and pacer.stepped() == ls.PUBLISH


def test_realtime_holds_each_state_until_its_due_time_and_catches_up_after_a_stall():
    pacer, clock = started(ls.PacerSettings(realtime=True))
    assert pacer.command(0)  # the first command starts the wall clock of the episode
    assert pacer.stepped() == ls.HOLD and pacer.holding
    assert pacer.wait_s() == pytest.approx(0.001)
    clock.advance(0.0009)
    assert pacer.poll() == ls.NOTHING
    clock.advance(0.0002)
    assert pacer.poll() == ls.PUBLISH and not pacer.holding
    pacer.sent()
    clock.advance(0.0102)  # a 10 ms stall: the command of tick 1 is late and the next ticks are due
    assert pacer.command(1) and pacer.late_ticks == 1
    assert pacer.stepped() == ls.PUBLISH  # behind the wall clock: at once, never skipped


def test_the_last_tick_finishes_the_episode():
    pacer, _ = started(n_ticks=2)
    assert pacer.command(0) and pacer.stepped() == ls.PUBLISH
    assert pacer.command(1) and pacer.stepped() == ls.FINISHED
    pacer.end()
    assert pacer.poll() == ls.NOTHING and not pacer.command(2)


def test_pairs_complete_in_any_order_and_a_resent_state_is_answered_again():
    pairing = ls.StatePairing()
    pairing.reset(100)
    assert pairing.tactile_half(1 * TICK_NS, 1, (0.1, 0.2, 0.3)) == ls.WAIT
    assert pairing.joints(0, (0.0, 0.0, 0.0, 0.0)) == ls.WAIT
    assert pairing.tactile_half(0, 0, (0.0, 0.0, 0.0)) == ls.STEP and pairing.tick == 0
    assert pairing.joints(1 * TICK_NS, (0.5, 0.1, 0.2, 0.3)) == ls.STEP
    assert (pairing.tick, pairing.q, pairing.tactile) == (1, (0.5, 0.1, 0.2, 0.3), (0.1, 0.2, 0.3))
    assert pairing.joints(1 * TICK_NS, (0.5, 0.1, 0.2, 0.3)) == ls.REANSWER  # hand_sim re-sent tick 1
    assert pairing.joints(0, (0.0,) * 4) == ls.WAIT  # older than the last answered: hand_sim moved on


def test_one_bogus_stamp_is_rejected_and_never_becomes_the_reference():
    pairing = ls.StatePairing()
    pairing.reset(5000)
    for tick in range(3):
        pairing.joints(tick * TICK_NS, (0.0,) * 4)
        assert pairing.tactile_half(tick * TICK_NS, tick, (0.0,) * 3) == ls.STEP
    future = 10**12 * TICK_NS  # a state stamped far in the future
    assert pairing.joints(future, (9.0,) * 4) == ls.REJECT
    assert pairing.tactile_half(future, 10**12, (9.0,) * 3) == ls.REJECT
    assert pairing.tactile_half(3 * TICK_NS, 4, (0.0,) * 3) == ls.REJECT  # tick disagrees with stamp
    assert pairing.joints(-TICK_NS, (0.0,) * 4) == ls.REJECT
    assert pairing.joints(5000 * TICK_NS, (0.0,) * 4) == ls.REJECT  # beyond the episode
    assert pairing.rejected == 5 and "beyond the episode" in pairing.last_rejection
    pairing.joints(3 * TICK_NS, (0.3,) * 4)
    assert pairing.tactile_half(3 * TICK_NS, 3, (0.0,) * 3) == ls.STEP and pairing.q == (0.3,) * 4


def test_polling_stops_for_a_while_when_it_keeps_being_preempted_and_resumes_after():
    clock = Clock()
    governor = ls.SpinGovernor(clock, windows=20, share=0.25, backoff_s=1.0, max_backoff_s=4.0)

    def windows(preempted, n=20):
        return [governor.record(preempted(i)) for i in range(n)][-1]

    for _ in range(10):  # quiet: an occasional preempted window (a VM pause) never stops polling
        assert windows(lambda i: i % 10 == 0) == 0.0
    assert governor.allows() and governor.backoffs == 0
    assert windows(lambda i: True) == 1.0  # beside a CPU-bound process: every window loses the core
    assert not governor.allows() and governor.backoffs == 1
    clock.advance(0.999)
    assert not governor.allows()
    clock.advance(0.002)
    assert governor.allows()  # tried again after backoff_s
    offs = []
    for _ in range(3):  # still contended: off twice as long each time, up to max_backoff_s
        offs.append(windows(lambda i: True))
        clock.advance(offs[-1])
    assert offs == [2.0, 4.0, 4.0] and governor.backoffs == 4
    assert windows(lambda i: False) == 0.0 and governor.allows()  # a passing probe halves the next one
    assert windows(lambda i: True) == 2.0
