"""`pbd-grasp play BAG [-r RATE] [-l] [--topics ...] [--start-offset S] [--clock [HZ]]`: run the `player` node.

Options mirror `ros2 bag play`; unset options keep the values of config/player.yaml (or of
`--params-file`). Exit code 0 when played, 1 for a bad bag (the error names file and byte offset).
"""
from __future__ import annotations

from pbd_grasp.graph.processes import ros_arguments
from pbd_grasp.infra import argtypes as _args

FLOAT_OPTIONS = ("rate", "start_offset_s", "clock_hz", "delay_s", "wait_for_subscribers_s")


def register(subparsers) -> None:
    parser = subparsers.add_parser("play", help="play a bag with its original timing (like ros2 bag play)",
                                   description=__doc__)
    parser.add_argument("bag", help="bag folder (with metadata.yaml) or .mcap file")
    parser.add_argument("-r", "--rate", type=_args.rate, help="speed factor (default 1.0)")
    parser.add_argument("-l", "--loop", action="store_true", default=None, help="repeat until stopped")
    parser.add_argument("--topics", nargs="+", help="play only these topics")
    parser.add_argument("-e", "--regex", "--include", dest="include_regex",
                        help="also play topics whose whole name matches this regex")
    parser.add_argument("-x", "--exclude-regex", "--exclude", dest="exclude_regex",
                        help="never play topics whose whole name matches this regex")
    parser.add_argument("--start-offset", type=_args.number(0.0, 1e9), dest="start_offset_s",
                        help="start this far in [s]")
    parser.add_argument("--clock", type=_args.number(0.0, 1000.0, open_low=True), nargs="?", const=40.0,
                        dest="clock_hz",
                        help="publish /clock with the bag time at this rate [Hz] (default 40)")
    parser.add_argument("-d", "--delay", type=_args.number(0.0, 3600.0), dest="delay_s",
                        help="sleep before playing [s]")
    parser.add_argument("--wait-for-subscribers", type=_args.number(0.0, 3600.0), dest="wait_for_subscribers_s",
                        help="wait up to this long until every played topic has a subscriber [s]")
    parser.add_argument("--params-file", type=_args.in_file, help="parameter YAML instead of config/player.yaml")
    parser.set_defaults(func=run)


def run(args) -> int:
    """Play the bag; returns the node's exit code."""
    from pbd_grasp.nodes import player  # imports rclpy: only when playing

    params = {"bag": args.bag}
    for key in ("include_regex", "exclude_regex"):
        if getattr(args, key) is not None:
            params[key] = getattr(args, key)
    params.update({key: float(getattr(args, key)) for key in FLOAT_OPTIONS if getattr(args, key) is not None})
    if args.loop:
        params["loop"] = True
    if args.topics:
        params["topics"] = list(args.topics)
    return player.main(["pbd-grasp-play", *ros_arguments("player", params, args.params_file)])
