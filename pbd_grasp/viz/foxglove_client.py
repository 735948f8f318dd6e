"""A Foxglove WebSocket protocol client (subprotocol foxglove.sdk.v1): what the Foxglove app does to
show a live topic, headless, to check a bridge and to load it in `pbd-grasp bench loop --bridge`.

It connects (websockets), reads `serverInfo` and `advertise` (channels with topic, encoding
'cdr', schemaName and the ros2msg schema text), subscribes ({"op": "subscribe", "subscriptions":
[{"id", "channelId"}]}) and decodes each binary message frame (opcode 0x01 | u32 subscription id |
u64 log time [ns] | CDR payload) with mcap_ros2's ROS 2 decoder built from the advertised schema
(not this project's code). `python -m pbd_grasp.viz.foxglove_client --url ws://localhost:8765`
prints what arrived per topic (one JSON object) after --seconds or on SIGTERM / Ctrl-C.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import signal
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01
_HEADER = struct.Struct("<BIQ")  # opcode, subscription id, log time [ns]


@dataclass
class Received:
    """What a client got: per topic the count, the last decoded message and the log times [ns]; the
    advertised channels (topic -> schema name) and the subscribed topics."""

    counts: dict[str, int] = field(default_factory=dict)
    last: dict[str, object] = field(default_factory=dict)
    log_times_ns: dict[str, list[int]] = field(default_factory=dict)
    advertised: dict[str, str] = field(default_factory=dict)
    subscribed: set[str] = field(default_factory=set)
    server_name: str = ""

    def summary(self, seconds: float) -> dict:
        return {"server": self.server_name, "seconds": round(seconds, 2), "advertised": len(self.advertised),
                "subscribed": sorted(self.subscribed), "counts": dict(sorted(self.counts.items())),
                "rate_hz": {t: round(n / seconds, 1) for t, n in sorted(self.counts.items())} if seconds > 0 else {}}


def _decoder(schema_name: str, encoding: str, text: str):
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    decode = DecoderFactory().decoder_for("cdr", Schema(id=1, name=schema_name, encoding=encoding, data=text.encode()))
    if decode is None:
        raise ValueError(f"no decoder for {schema_name} [{encoding}]")
    return decode


async def collect(url: str, topics: set[str] | None = None, seconds: float = 10.0,
                  done: Callable[[Received], bool] = lambda r: False, stop: asyncio.Event | None = None,
                  keep_times: bool = False, on_subscribed: Callable[[Received], None] = lambda r: None) -> Received:
    """Connect to `url`, subscribe to `topics` (None: every advertised channel, also those advertised
    later) and decode what arrives until `seconds` [s] passed, `done(received)` is true or `stop` is
    set, or the server closes the connection. keep_times: keep every log time [ns] per topic.
    on_subscribed(received) after each subscribe."""
    from websockets.asyncio.client import connect
    from websockets.exceptions import ConnectionClosed

    got = Received()
    subs: dict[int, tuple[str, object, int]] = {}  # subscription id -> topic, decoder, channel id
    end = time.monotonic() + seconds
    async with connect(url, subprotocols=[SUBPROTOCOL], max_size=None, compression=None) as ws:
        while (left := end - time.monotonic()) > 0 and not done(got) and not (stop and stop.is_set()):
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=min(left, 0.2))
            except asyncio.TimeoutError:
                continue
            except ConnectionClosed:  # the bridge went away (its graph stopped): what arrived is the answer
                break
            if isinstance(frame, str):
                await _on_text(ws, json.loads(frame), got, subs, topics, on_subscribed)
            elif frame and frame[0] == MESSAGE_DATA:
                _, sub_id, log_time = _HEADER.unpack_from(frame)
                if sub_id not in subs:
                    continue
                topic, decode, _ = subs[sub_id]
                got.last[topic] = decode(bytes(frame[_HEADER.size:]))
                got.counts[topic] = got.counts.get(topic, 0) + 1
                if keep_times:
                    got.log_times_ns.setdefault(topic, []).append(log_time)
        if subs:
            try:
                await ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": list(subs)}))
            except ConnectionClosed:  # closed while we stopped: nothing left to unsubscribe from
                pass
    return got


async def _on_text(ws, msg: dict, got: Received, subs: dict, topics, on_subscribed) -> None:
    op = msg.get("op")
    if op == "serverInfo":
        got.server_name = msg.get("name", "")
    elif op == "advertise":
        request = []
        for ch in msg.get("channels", []):
            got.advertised[ch["topic"]] = ch.get("schemaName", "")
            if ch.get("encoding") != "cdr" or (topics is not None and ch["topic"] not in topics):
                continue
            sub_id = max(subs, default=0) + 1
            decode = _decoder(ch["schemaName"], ch.get("schemaEncoding", "ros2msg"), ch["schema"])
            subs[sub_id] = (ch["topic"], decode, ch["id"])
            request.append({"id": sub_id, "channelId": ch["id"]})
            got.subscribed.add(ch["topic"])
        if request:
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": request}))
            on_subscribed(got)
    elif op == "unadvertise":
        gone = set(msg.get("channelIds", []))
        for sub_id in [s for s, (_, _, channel) in subs.items() if channel in gone]:
            subs.pop(sub_id)


def main(argv=None) -> int:
    """Command line: subscribe, decode, print one JSON summary (after --seconds, SIGTERM or Ctrl-C)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", default="ws://127.0.0.1:8765")
    parser.add_argument("--topics", default="", help="comma-separated topics (default: every channel)")
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args(argv)
    topics = set(filter(None, args.topics.split(","))) or None

    async def run() -> tuple[Received, float]:
        stop = asyncio.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            asyncio.get_running_loop().add_signal_handler(sig, stop.set)
        start = time.monotonic()
        got = await collect(args.url, topics, args.seconds, stop=stop,
                            on_subscribed=lambda r: print(f"SUBSCRIBED {len(r.subscribed)}", flush=True))
        return got, time.monotonic() - start

    got, seconds = asyncio.run(run())
    print(json.dumps(got.summary(seconds)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
