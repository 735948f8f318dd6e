# Node `recorder` (pbd_grasp/nodes/recorder.py): records topics into a rosbag2 MCAP bag folder.
# Topic selection as `ros2 bag record [topics] -e REGEX -x REGEX`: a topic is recorded if it is listed
# in `topics` or matches `include_regex`; with neither set every topic is; `exclude_regex` wins.
/**/recorder:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    output: ""              # bag folder to create (must not exist); "" = rosbag2_YYYY_MM_DD-HH_MM_SS here
    topics: [""]            # exact topic names; [""] = none listed (a parameter file cannot hold [])
    include_regex: ""       # whole-name regex of topics to record; "" = none
    exclude_regex: "/viewer/.*|.*/_action/.*" # whole-name regex of topics never to record ("" = none): the
                                # viewers' 30 Hz mirrors of the 1 kHz topics, which repeat every 33rd of their
                                # messages, and actions' hidden status/feedback topics (as ros2 bag record)
    max_bag_size: 0         # start a new .mcap file once one reaches this size [bytes]; 0 = never split
    chunk_size: 1048576     # uncompressed MCAP chunk [bytes]: the compression unit
    flush_s: 0.5            # a chunk is written at least this often [s]: a SIGKILL loses at most this much
    compression: zstd       # chunk compression: zstd | none
    polling_interval_s: 0.1 # how often the graph is scanned for new topics [s] (ros2 bag: 100 ms)
    queue_depth: 1000       # keep-last depth of each subscription [messages]; 1 s at 1 kHz rides out stalls
