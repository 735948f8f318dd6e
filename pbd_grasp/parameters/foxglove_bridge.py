"""Parameters of node `foxglove_bridge` (pbd_grasp.nodes.foxglove_bridge; config/foxglove_bridge.yaml)."""
from pbd_grasp.parameters import Parameter, Schema

SCHEMA = Schema("foxglove_bridge", [
    Parameter("host", "127.0.0.1", "address the Foxglove WebSocket server listens on ('0.0.0.0' = every one)"),
    Parameter("port", 8765, "its TCP port (0 = any free port, logged)", "", 0, 65535),
    Parameter("max_rate_hz", 30.0, "most messages per second forwarded per topic (the 1 kHz streams are "
              "decimated; 0 = every message)", "Hz", 0.0, 100_000.0),
    Parameter("discover_s", 1.0, "how often the graph is scanned for new and vanished topics", "s", 0.0, 60.0,
              open_low=True),
    Parameter("exclude_regex", "", "never serve topics whose whole name matches ('' = serve every topic)"),
])
