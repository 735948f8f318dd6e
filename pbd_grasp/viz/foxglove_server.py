"""The Foxglove side of the bridge (node `foxglove_bridge`): a Foxglove WebSocket server (the Foxglove
SDK for Python, foxglove-sdk) with one channel per ROS topic, ros2msg schema and CDR payload.

`FoxgloveServer.advertise(topic, type)` creates the channel (schema = the type's full message
definition, as in the bags: pbd_grasp.bag.definitions), `log(topic, cdr, log_time_ns)` forwards one
serialized message to the subscribed clients, at most `max_rate_hz` messages per second per topic
(the 1 kHz streams are decimated: a viewer draws ~60 frames/s). Which topics clients want is told by
`changes()`: the SDK reports subscriptions on its own threads; they are queued and `wake` (e.g. a ROS
guard condition's trigger) is called, so that the caller subscribes to ROS only for topics somebody
looks at. Plain Python: no rclpy.
"""
from __future__ import annotations

import queue
from collections.abc import Callable

import foxglove
from foxglove import Channel, Schema

from pbd_grasp.bag.definitions import full_definition
from pbd_grasp.vocabulary import NS_PER_S

SUBPROTOCOL = "foxglove.sdk.v1"  # what clients ask for (the SDK also speaks foxglove.sdk.v1.1)


class _Listener:
    """foxglove.websocket.ServerListener (only the subscription callbacks), on the SDK's threads:
    queue the change and wake the caller, nothing else."""

    def __init__(self, events: queue.SimpleQueue, wake: Callable[[], None]) -> None:
        self._events, self._wake = events, wake

    def on_subscribe(self, client, channel) -> None:
        self._events.put((channel.topic, client.id, True))
        self._wake()

    def on_unsubscribe(self, client, channel) -> None:  # also on disconnect and on unadvertise
        self._events.put((channel.topic, client.id, False))
        self._wake()


class FoxgloveServer:
    """A Foxglove WebSocket server serving ROS topics.

    Args:
        host, port: where to listen (port 0: any free port, see `port`).
        max_rate_hz: most messages per second forwarded per topic (0 = every message).
        wake: called (on an SDK thread) when a client subscribed or unsubscribed.
        name: the server name clients show.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 8765, max_rate_hz: float = 0.0,
                 wake: Callable[[], None] = lambda: None, name: str = "pbd_grasp") -> None:
        self._events: queue.SimpleQueue = queue.SimpleQueue()
        self._context = foxglove.Context()
        self._min_gap_ns = int(NS_PER_S / max_rate_hz) if max_rate_hz > 0 else 0
        self._channels: dict[str, Channel] = {}
        self._last_ns: dict[str, int] = {}
        self._clients: dict[str, set[int]] = {}
        self.forwarded: dict[str, int] = {}  # messages sent on per topic
        try:
            self._server = foxglove.start_server(name=name, host=host, port=port, context=self._context,
                                                 server_listener=_Listener(self._events, wake))
        except RuntimeError as exc:  # the SDK's error for a port in use or a bad address
            raise OSError(f"cannot serve Foxglove WebSocket on {host}:{port}: {exc}") from None

    @property
    def port(self) -> int:
        """The port the server listens on."""
        return self._server.port

    def advertise(self, topic: str, type_name: str) -> None:
        """Offer `topic` of ROS type `type_name` ('pkg/msg/Type') to clients (a no-op if offered).

        Raises pbd_grasp.bag.definitions.DefinitionNotFound when the type's definition is not installed.
        """
        if topic in self._channels:
            return
        schema = Schema(name=type_name, encoding="ros2msg", data=full_definition(type_name).encode())
        self._channels[topic] = Channel(topic, schema=schema, message_encoding="cdr", context=self._context,
                                        metadata={"ros_type": type_name})
        self.forwarded.setdefault(topic, 0)

    def unadvertise(self, topic: str) -> None:
        """Withdraw `topic` (its publishers are gone); clients are told."""
        channel = self._channels.pop(topic, None)
        if channel is not None:
            channel.close()

    def advertised(self) -> set[str]:
        """The topics offered now."""
        return set(self._channels)

    def changes(self) -> list[tuple[str, bool]]:
        """Topics whose first client subscribed (True) or whose last client left (False) since the
        last call, in order; call from the thread that owns the ROS side."""
        out = []
        while True:
            try:
                topic, client, subscribed = self._events.get_nowait()
            except queue.Empty:
                return out
            clients = self._clients.setdefault(topic, set())
            before = bool(clients)
            (clients.add if subscribed else clients.discard)(client)
            if bool(clients) != before:
                out.append((topic, bool(clients)))

    def log(self, topic: str, data: bytes, log_time_ns: int) -> bool:
        """Forward one CDR message received at log_time_ns [ns since the epoch]; False when it was
        decimated away or nobody listens."""
        channel = self._channels.get(topic)
        if channel is None:
            return False
        if self._min_gap_ns and log_time_ns - self._last_ns.get(topic, 0) < self._min_gap_ns:
            return False
        self._last_ns[topic] = log_time_ns
        channel.log(data, log_time=log_time_ns)
        self.forwarded[topic] += 1
        return True

    def stop(self) -> None:
        """Close every channel and stop the server (clients are disconnected)."""
        for topic in list(self._channels):
            self.unadvertise(topic)
        self._server.stop()
