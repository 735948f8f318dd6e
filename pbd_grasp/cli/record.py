"""`pbd-grasp record [topics] -o BAG -e REGEX -x REGEX -b BYTES`: run the `recorder` node in this process.

Options mirror `ros2 bag record`; unset options keep the values of config/recorder.yaml (or of
`--params-file`). Stop with Ctrl-C (or SIGTERM): the bag is finished and the counts are logged.
"""
from __future__ import annotations

from pbd_grasp.graph.processes import ros_arguments
from pbd_grasp.infra import argtypes as _args


def register(subparsers) -> None:
    parser = subparsers.add_parser("record", help="record topics into an MCAP bag (like ros2 bag record)",
                                   description=__doc__)
    parser.add_argument("topics", nargs="*", help="topic names to record (default: every topic)")
    parser.add_argument("-a", "--all", action="store_true",
                        help="record every topic (the default without topics or --regex)")
    parser.add_argument("-o", "--output", help="bag folder to create (default: rosbag2_<date>-<time>)")
    parser.add_argument("-e", "--regex", "--include", dest="include_regex",
                        help="also record topics whose whole name matches this regex")
    parser.add_argument("-x", "--exclude-regex", "--exclude", dest="exclude_regex",
                        help="never record topics whose whole name matches this regex")
    parser.add_argument("-b", "--max-bag-size", type=_args.count(0, 2**62),
                        help="split files at this size [bytes]; 0 = never")
    parser.add_argument("--chunk-size", type=_args.count(1024, 1 << 30), help="uncompressed MCAP chunk size [bytes]")
    parser.add_argument("--compression", choices=("zstd", "none"), help="chunk compression")
    parser.add_argument("--params-file", type=_args.in_file, help="parameter YAML instead of config/recorder.yaml")
    parser.set_defaults(func=run)


def run(args) -> int:
    """Record until interrupted; returns the node's exit code."""
    if args.all and (args.topics or args.include_regex):
        print("pbd-grasp record: --all cannot be combined with topics or --regex")
        return 2
    from pbd_grasp.nodes import recorder  # imports rclpy: only when recording

    params = {key: getattr(args, key) for key in ("output", "include_regex", "exclude_regex")
              if getattr(args, key) is not None}
    params.update({key: getattr(args, key) for key in ("max_bag_size", "chunk_size", "compression")
                   if getattr(args, key) is not None})
    if args.topics:
        params["topics"] = list(args.topics)
    return recorder.main(["pbd-grasp-record", *ros_arguments("recorder", params, args.params_file)])
