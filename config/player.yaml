# Node `player` (pbd_grasp/nodes/player.py): plays a bag folder (or .mcap file) like `ros2 bag play`.
# Topic selection as for the recorder: listed in `topics` or matching `include_regex` (neither set:
# all topics), never those matching `exclude_regex`.
/**/player:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    bag: ""                     # bag folder or .mcap file to play (required)
    rate: 1.0                   # playback speed factor (ros2 bag play --rate)
    loop: false                 # start over when done, until stopped (--loop)
    topics: [""]                # exact topic names; [""] = none listed (a parameter file cannot hold [])
    include_regex: ""           # whole-name regex of topics to play; "" = none
    exclude_regex: ""           # whole-name regex of topics never to play; "" = none
    start_offset_s: 0.0         # start this far into the bag [s] (--start-offset)
    clock_hz: 0.0               # publish /clock with bag time at this rate [Hz]; 0 = off (--clock 40)
    delay_s: 0.0                # sleep before playing [s] (--delay), e.g. to let subscribers discover
    wait_for_subscribers_s: 0.0 # wait up to this long until every played topic has a subscriber [s]
    queue_depth: 1000           # keep-last depth of each publisher [messages] (1 s at 1 kHz: a reader stalled
                                # by a large image must still get every message); latched topics use 1
