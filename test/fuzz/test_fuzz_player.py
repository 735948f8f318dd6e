"""Message fuzzer, player: it subscribes to nothing and offers no service. Its inputs are its parameters
and the bag it plays. The parameters are fuzzed here: adversarial values (NaN, +-inf, huge, negative,
wrong types, 4 kB and unicode strings, empty and oversized arrays) through the schema check the node
runs at start (pbd_grasp.parameters: a refused value ends the node with exit code 2 naming the
parameter), then the process itself with one refused value, and the valid bag still played. The bag's
contents (damaged .mcap and metadata.yaml) are not fuzzed here: skipped, see the tally."""
from __future__ import annotations

import math

import numpy as np
from fuzz_harness import BAD, OK, Tally, fuzz_seed, poll_until
from fuzz_values import LONG_STRING, UNICODE
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from pbd_grasp.bag import BagWriter, TopicInfo, qos_profile
from pbd_grasp.graph.processes import Launcher
from pbd_grasp.parameters.player import SCHEMA
from pbd_grasp.ros.qos import LOCKSTEP

SEED = fuzz_seed(19)
COUNT = 520
TOPIC = "/fuzz/joint_states"
_VALUES = [float("nan"), float("inf"), float("-inf"), 1e300, -1e300, -1.0, 0.0, 1.0, 0, -1, 2 ** 63, 2 ** 31,
           True, False, "", LONG_STRING, UNICODE, "1.0", [], [""] * 10_000, [1.0], [float("nan")], None]


def _write_bag(path) -> list[bytes]:
    data = [serialize_message(JointState(name=["a", "b"], position=[float(i), -1.0])) for i in range(50)]
    with BagWriter(path) as bag:
        bag.add_topic(TopicInfo(TOPIC, "sensor_msgs/msg/JointState", [qos_profile()]))
        for i, raw in enumerate(data):
            bag.write(TOPIC, raw, 1_000_000_000 + i * 1_000_000)
    return data


def param_expect(parameter, value) -> str:
    """OK when `value` has the parameter's type and lies within its bounds (an independent reading of
    its declaration), else BAD."""
    kind = parameter.kind
    items = value if kind.endswith("_array") else [value]
    if kind.endswith("_array"):
        if not isinstance(value, list) or (parameter.length is not None and len(value) != parameter.length):
            return BAD
        kind = kind[:-6]
    python = {"bool": bool, "integer": int, "double": float, "string": str}[kind]
    for v in items:
        if type(v) is not python:
            return BAD
        if kind in ("integer", "double"):
            if not math.isfinite(v) or (parameter.low is not None and (v < parameter.low or parameter.open_low
                                                                        and v == parameter.low)):
                return BAD
            if parameter.high is not None and v > parameter.high:
                return BAD
        if parameter.choices and v not in parameter.choices:
            return BAD
    return OK


def test_fuzz_player(graph, tmp_path):
    tally = Tally("player", tmp_path, SEED)
    tally.skip("bag contents", "damaged .mcap / metadata.yaml: the bag fuzzer of the bags work "
                               "(test_bag_fuzz.py) feeds them to the player's validation")
    rng = np.random.default_rng(SEED)
    params = list(SCHEMA)
    refused_example = None
    for i in range(COUNT):
        parameter = params[i % len(params)] if i < 2 * len(params) else params[int(rng.integers(len(params)))]
        value = _VALUES[int(rng.integers(len(_VALUES)))]
        expected = param_expect(parameter, value)
        try:
            SCHEMA.validate({"bag": "x", parameter.name: value})
        except ValueError as exc:
            if f"parameter '{parameter.name}'" not in str(exc):
                tally.fail(parameter.name, "refused without naming the parameter", detail=str(exc)[:200])
            tally.record(parameter.name, False, expected, None)
            if refused_example is None and isinstance(value, float) and not math.isfinite(value):
                refused_example = (parameter.name, value)
        except Exception as exc:  # noqa: BLE001 - the node would die with a traceback
            tally.fail(parameter.name, f"crash: {type(exc).__name__}: {exc}"[:300], detail=repr(value)[:60])
        else:
            tally.record(parameter.name, True, expected, None, f"{parameter.name}={value!r}"[:100])

    valid = tmp_path / "valid"
    sent = _write_bag(valid)
    with Launcher(tmp_path / "player_logs") as own:  # a player that ends is no death of the graph
        name, value = refused_example or ("rate", float("nan"))
        bad = own.start("player", {"bag": str(valid), name: value}, name="player_bad")
        code = bad.popen.wait(30)
        if code != 2 or f"parameter '{name}'" not in bad.tail():
            tally.fail("player", f"{name}={value}: exit code {code}", detail=bad.tail())
        played = graph.collect(JointState, TOPIC, LOCKSTEP)
        good = own.start("player", {"bag": str(valid), "wait_for_subscribers_s": 10.0}, name="player_good")
        try:
            poll_until(graph, lambda: len(played) >= len(sent), 30.0, "the valid bag played")
        except Exception as exc:  # noqa: BLE001 - reported
            tally.fail("player", "the valid bag was not played", detail=f"{exc} {good.tail()}")
        got = [(list(m.name), list(m.position)) for m in played]
        if got != [(["a", "b"], [float(i), -1.0]) for i in range(len(sent))]:
            tally.fail("player", "the valid bag was played with other messages", detail=str(got[:3]))
    tally.report()
    tally.check()
