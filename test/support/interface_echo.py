"""A separate process for the round-trip test: echoes every pbd_grasp_msgs message type from
/roundtrip/<Type>/in to /roundtrip/<Type>/out, and serves /roundtrip/<Srv>: it answers the filled
response when the request arrived with every field intact, else an empty response."""
import sys

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from interface_values import equal, filled, interface_types  # noqa: E402

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main():
    rclpy.init()
    node = rclpy.create_node("interface_echo")
    messages, services = interface_types()
    keep = []
    for cls in messages:
        out = node.create_publisher(cls, f"/roundtrip/{cls.__name__}/out", QOS)
        keep.append(node.create_subscription(cls, f"/roundtrip/{cls.__name__}/in", out.publish, QOS))
    for srv in services:
        def answer(request, response, srv=srv):
            return filled(srv.Response, 3) if equal(request, filled(srv.Request, 2)) else response
        keep.append(node.create_service(srv, f"/roundtrip/{srv.__name__}", answer))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
