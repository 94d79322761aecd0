"""Fixtures for live playback tests: an OSC receiver on loopback."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import pytest
from pythonosc.dispatcher import Dispatcher
from pythonosc.osc_server import ThreadingOSCUDPServer

from percscore.live.pacer import realtime_priority


@dataclass
class Received:
    """Messages a loopback OSC server got: (perf_counter at arrival, address, args)."""

    messages: list[tuple[float, str, tuple]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def of(self, address: str) -> list[tuple[float, tuple]]:
        with self.lock:
            return [(t, a) for t, addr, a in self.messages if addr == address]


@pytest.fixture
def osc_receiver():
    """A python-osc ThreadingOSCUDPServer on 127.0.0.1, port chosen by the OS (port 0).

    Yields (host, port, Received).  Arrival times are read first thing in the handler.
    """
    got = Received()

    def handler(address, *args):
        t = time.perf_counter()
        with got.lock:
            got.messages.append((t, address, args))

    disp = Dispatcher()
    disp.set_default_handler(handler)
    server = ThreadingOSCUDPServer(("127.0.0.1", 0), disp)

    def serve() -> None:
        # The receiver stands for a sound engine, which runs with real-time priority
        # (Pd -rt, scsynth, JACK); without it, on a loaded machine the *receiver's* wake-up
        # delay would be measured instead of the sender's pacing.  Handler threads inherit it.
        with realtime_priority():
            server.serve_forever(poll_interval=0.05)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield server.server_address[0], server.server_address[1], got
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)
