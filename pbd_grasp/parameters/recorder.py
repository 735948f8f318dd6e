"""Parameters of node `recorder` (pbd_grasp.nodes.recorder; config/recorder.yaml), like `ros2 bag record`."""
from pbd_grasp.lane.lockstep import VIEWER_TOPICS
from pbd_grasp.parameters import Parameter, Schema

COMPRESSIONS = ("zstd", "none")
ACTION_TOPICS = r".*/_action/.*"  # an action's hidden status and feedback topics (ros2 bag leaves them out too)
NOT_RECORDED = f"{VIEWER_TOPICS}|{ACTION_TOPICS}"  # the default exclude_regex

SCHEMA = Schema("recorder", [
    Parameter("output", "", "bag folder to create (must not exist); '' = rosbag2_YYYY_MM_DD-HH_MM_SS here"),
    Parameter("topics", [""], "exact topic names to record (with include_regex: either); [''] = none listed"),
    Parameter("include_regex", "", "record topics whose whole name matches (ros2 bag record -e)"),
    Parameter("exclude_regex", NOT_RECORDED, "never record topics whose whole name matches (ros2 bag record -x; "
              "default: the viewers' 30 Hz mirrors of the 1 kHz topics and actions' hidden topics: a grasp's "
              "outcome is on /grasp/result)"),
    Parameter("max_bag_size", 0, "start a new .mcap file once one reaches this size; 0 = never split", "bytes",
              0, 2**62),
    Parameter("chunk_size", 1 << 20, "uncompressed MCAP chunk: the compression unit", "bytes", 1024, 1 << 30),
    Parameter("flush_s", 0.5, "a chunk is written at least this often, so a SIGKILL loses at most this much "
              "(and one chunk)", "s", 0.0, 60.0, open_low=True),
    Parameter("compression", "zstd", "chunk compression", choices=COMPRESSIONS),
    Parameter("polling_interval_s", 0.1, "how often the graph is scanned for new topics", "s", 0.0, 10.0,
              open_low=True),
    Parameter("queue_depth", 1000, "keep-last depth of each subscription", "messages", 1, 100_000),
])
