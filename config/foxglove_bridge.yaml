# Foxglove WebSocket bridge (node `foxglove_bridge`, pbd_grasp.nodes.foxglove_bridge): every topic of the
# graph for the Foxglove app (Open connection -> Foxglove WebSocket -> ws://localhost:8765).
/**/foxglove_bridge:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    host: 127.0.0.1        # listen address ('0.0.0.0': reachable from other machines)
    port: 8765             # the Foxglove app's default; 0 = any free port (logged)
    max_rate_hz: 30.0      # per topic: the 1 kHz streams (their ~30 Hz mirrors) reach the app at 30/s (0 = every message)
    discover_s: 1.0        # graph scan for new / vanished topics [s]
    exclude_regex: ""      # topics never served ('' = none)
