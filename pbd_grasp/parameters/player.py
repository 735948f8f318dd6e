"""Parameters of node `player` (pbd_grasp.nodes.player; config/player.yaml), like `ros2 bag play`."""
from pbd_grasp.parameters import Parameter, Schema
from pbd_grasp.robot import limits

SCHEMA = Schema("player", [
    Parameter("bag", "", "bag folder or .mcap file to play (required)"),
    Parameter("rate", 1.0, "playback speed factor", "", 0.0, 1000.0, open_low=True),
    Parameter("loop", False, "start over when done, until stopped"),
    Parameter("topics", [""], "exact topic names to play (with include_regex: either); [''] = none listed"),
    Parameter("include_regex", "", "play topics whose whole name matches"),
    Parameter("exclude_regex", "", "never play topics whose whole name matches"),
    Parameter("start_offset_s", 0.0, "start this far into the bag", "s", 0.0, 1e9),
    Parameter("clock_hz", 0.0, "publish /clock with the bag time at this rate; 0 = no /clock", "Hz", 0.0, 1000.0),
    Parameter("delay_s", 0.0, "sleep this long before playing", "s", 0.0, limits.MAX_WAIT_S),
    Parameter("wait_for_subscribers_s", 0.0, "wait up to this long until every played topic has a subscriber",
              "s", 0.0, limits.MAX_WAIT_S),
    Parameter("queue_depth", 1000, "keep-last depth of each publisher (latched topics use 1)", "messages", 1,
              100_000),
])
