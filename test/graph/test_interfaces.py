"""Every custom message and service type crosses a process boundary with its values intact."""
import os
import subprocess
import sys
from pathlib import Path

import pytest
from interface_values import equal, filled, interface_types
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

SUPPORT = Path(__file__).parents[1] / "support"
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
MESSAGES, SERVICES = interface_types()


def test_package_defines_the_cells_interfaces():
    names = {cls.__name__ for cls in MESSAGES} | {srv.__name__ for srv in SERVICES}
    for required in ("TactileArray", "HandCommand", "ObjectDetection", "ObjectDetectionArray",
                     "DemonstrationEvent", "HumanGrasp", "GraspPlan", "GraspResult", "ResetScene",
                     "PlanGrasp", "ExecuteGrasp", "RecognizeObjects"):
        assert required in names


@pytest.fixture
def echo_process(graph, tmp_path):
    log = open(tmp_path / "echo.log", "wb")
    process = subprocess.Popen([sys.executable, str(SUPPORT / "interface_echo.py")], stdout=log,
                               stderr=subprocess.STDOUT, env=dict(os.environ))
    try:
        graph.wait_for_services([f"/roundtrip/{s.__name__}" for s in SERVICES], timeout_s=30)
        yield process
    finally:
        process.terminate()
        process.wait(10)
        log.close()




@pytest.mark.usefixtures("echo_process")
def test_every_type_round_trips_between_processes(graph):
    rclpy_node = graph.node
    received = {}
    publishers = []
    for index, cls in enumerate(MESSAGES):
        rclpy_node.create_subscription(cls, f"/roundtrip/{cls.__name__}/out",
                                       lambda msg, name=cls.__name__: received.setdefault(name, msg), QOS)
        publishers.append((cls, rclpy_node.create_publisher(cls, f"/roundtrip/{cls.__name__}/in", QOS), index))
    graph.wait_for_topics([f"/roundtrip/{cls.__name__}/out" for cls in MESSAGES], timeout_s=30)
    for cls, publisher, index in publishers:
        publisher.publish(filled(cls, 10 + index))

    responses = {}
    for srv in SERVICES:
        client = rclpy_node.create_client(srv, f"/roundtrip/{srv.__name__}")
        assert client.wait_for_service(timeout_sec=10)
        responses[srv.__name__] = client.call_async(filled(srv.Request, 2))

    graph.spin_until(lambda: len(received) == len(MESSAGES) and all(f.done() for f in responses.values()), 30.0,
                     "every round trip")

    assert sorted(received) == sorted(cls.__name__ for cls in MESSAGES)
    for cls, _, index in publishers:
        assert equal(received[cls.__name__], filled(cls, 10 + index)), cls.__name__
    for srv in SERVICES:
        assert responses[srv.__name__].done(), srv.__name__
        assert equal(responses[srv.__name__].result(), filled(srv.Response, 3)), srv.__name__
