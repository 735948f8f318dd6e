"""Drive a running cell from Python: one grasp canceled halfway, one completed.

Start the robot side first (another shell, same ROS_DOMAIN_ID):
    pbd-grasp nodes robot                      # hand_sim + hybrid_controller
then:
    python examples/commander_demo.py [--namespace /] [--domain-id N] [--object rice_box] [--grasp wrap]

It prints the feedback of both grasps (<= 4 lines per second of simulated time), the canceled grasp's
outcome and how many ticks the cancel took after the last feedback it had seen (the feedback comes at
most 25 times a second of wall time: in lockstep every ~100 ticks, so the lane moves on between a
feedback and the cancel it prompts), and the completed grasp's result; exit code 0 when the
first grasp ended canceled and the second reached force closure.
"""
from __future__ import annotations

import argparse
import sys

from pbd_grasp.graph.commander import Commander
from pbd_grasp.vocabulary import CANCELED, FORCE_CLOSURE, TablePose

PRINT_EVERY_S = 0.25  # at least this much simulated time between two feedback lines [s]


def watch(task, cancel_at_s: float | None = None) -> int | None:
    """Print the task's feedback until it completes; cancel it once its episode time reaches
    cancel_at_s [s]. Returns the episode tick at which the cancel was asked (None: not canceled)."""
    printed = -PRINT_EVERY_S
    canceled_at = None
    while not task.is_complete():
        f = task.feedback()
        if f is None:
            continue
        if f.episode_time - printed >= PRINT_EVERY_S:
            printed = f.episode_time
            pads = " ".join(f"{p:5.2f}" for p in f.pad_forces)
            print(f"  t {f.episode_time:5.3f} s  phase {f.phase or '-':8s}  pad sum {f.pad_force_sum:5.2f} N "
                  f"(closure set-point {f.force_setpoint:4.2f} N)  pads [{pads}] N  contacts {f.contacts}", flush=True)
        if cancel_at_s is not None and canceled_at is None and f.episode_time >= cancel_at_s:
            canceled_at = f.tick
            print(f"  cancel at tick {canceled_at}: {'taken' if task.cancel() else 'too late'}", flush=True)
    return canceled_at


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--namespace", default="/", help="the cell's namespace")
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: the environment's)")
    parser.add_argument("--object", default="rice_box")
    parser.add_argument("--grasp", default="wrap", help="Barrett grasp")
    parser.add_argument("--cancel-at", type=float, default=1.0, help="episode time of the cancel [s]")
    args = parser.parse_args(argv)

    with Commander(args.namespace, args.domain_id) as cell:
        cell.wait_until_ready(teacher=False)
        cell.reset_scene({args.object: TablePose(0.0, 0.0, 0.0)}, target=args.object)

        first = cell.start_grasp(cell.plan_grasp(args.object, args.grasp, plan_id="commander_canceled"))
        print(f"grasp 1 '{first.plan.plan_id}' accepted: cancel at {args.cancel_at} s", flush=True)
        asked = watch(first, args.cancel_at)
        r1 = first.result()
        ticks = [f.tick for f in first.feedbacks]
        spacing = max((b - a for a, b in zip(ticks, ticks[1:])), default=0)
        took = "" if asked is None else (f", cancel took {round(r1.result.sim_time * 1000) - asked} ticks after the "
                                         f"feedback of tick {asked} (feedback every <= {spacing} ticks)")
        print(f"grasp 1: {first.status}, outcome {r1.result.outcome} after {r1.result.sim_time:.3f} s{took} "
              f"(error {r1.error_code}: {r1.error_msg})", flush=True)

        second = cell.start_grasp(cell.plan_grasp(args.object, args.grasp, plan_id="commander_completed"))
        print(f"grasp 2 '{second.plan.plan_id}' accepted", flush=True)
        watch(second)
        r2 = second.result()
        g = r2.result
        print(f"grasp 2: {second.status}, outcome {g.outcome}, epsilon_l1 {g.epsilon_l1:.4f}, volume_l1 "
              f"{g.volume_l1:.4g}, contact force {g.grasp_force:.2f} N, {len(g.contacts)} contacts after "
              f"{g.sim_time:.3f} s ({g.wall_time:.2f} s wall; {len(second.feedbacks)} feedback messages)", flush=True)
    return 0 if r1.result.outcome == CANCELED and g.outcome == FORCE_CLOSURE else 1


if __name__ == "__main__":
    sys.exit(main())
