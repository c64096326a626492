import math
import socket
import struct
import time

import numpy as np
import pytest

from cueing.vestibular import GRAVITY
from scenarios.errors import InputError
from scenarios.sources.live.packets import ForzaFormat, GenericFormat
from scenarios.sources.live.receiver import PacketReceiver, parse_address, remote_warning

STIMULUS = np.array([1.0, -0.5, GRAVITY, 0.0, 0.1, -0.2])


def send_and_drain(receiver, packets, timeout_s=2.0):
    """Send datagrams to the receiver and drain until all have arrived (bounded in time)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        for p in packets:
            sender.sendto(p, receiver.address)
    drains, start, seen = [], time.monotonic(), receiver.counters.received
    while receiver.counters.received - seen < len(packets) and time.monotonic() - start < timeout_s:
        drains.append(receiver.drain(time.monotonic()))
        time.sleep(0.002)
    assert receiver.counters.received - seen == len(packets), "loopback lost datagrams"
    return drains


def newest(drains):
    samples = [d.sample for d in drains if d.sample is not None]
    return samples[-1] if samples else None


def test_addresses_default_to_loopback_and_warn_otherwise():
    assert parse_address("5300") == ("127.0.0.1", 5300)
    assert parse_address("localhost:5301") == ("127.0.0.1", 5301)
    assert parse_address("0.0.0.0", default_port=5300) == ("0.0.0.0", 5300)
    assert remote_warning("127.0.0.1") is None and "other machines" in remote_warning("0.0.0.0")
    for bad in ("example.com:1", "127.0.0.1:99999", "127.0.0.1:x"):
        with pytest.raises(InputError):
            parse_address(bad)
    with PacketReceiver(GenericFormat()) as receiver:
        assert receiver.address[0] == "127.0.0.1" and receiver.warning is None


def test_newest_valid_sample_and_ordering_counters():
    fmt = GenericFormat()
    with PacketReceiver(fmt, resync_s=1.0) as receiver:
        drains = send_and_drain(receiver, [fmt.encode(t, STIMULUS + t) for t in (1.0, 1.02, 1.04)])
        assert newest(drains).source_time_s == 1.04
        # reordered, duplicated, then a jump back by more than resync_s (the source restarted)
        drains = send_and_drain(receiver, [fmt.encode(t, STIMULUS) for t in (1.08, 1.06, 1.08, 1.04)])
        assert newest(drains).source_time_s == 1.08
        c = receiver.counters
        assert (c.accepted, c.dropped["out_of_order"], c.dropped["duplicate"], c.resyncs) == (4, 2, 1, 0)
        drains = send_and_drain(receiver, [fmt.encode(0.01, STIMULUS)])
        assert newest(drains).source_time_s == 0.01 and c.resyncs == 1
        np.testing.assert_allclose(newest(drains).stimulus, STIMULUS, rtol=1e-6)


def test_short_nan_oversized_and_paused_packets_are_counted_and_dropped():
    fmt = ForzaFormat()
    good = fmt.encode(2.0, STIMULUS)
    nan = bytearray(good)
    struct.pack_into("<f", nan, 48, math.nan)  # AngularVelocityY
    bad = [good[:231], bytes(nan), good + b"\xff" * 500, b"\x00" * 5000, fmt.encode(2.5, STIMULUS, paused=True)]
    with PacketReceiver(fmt) as receiver:
        drains = send_and_drain(receiver, [*bad, good])
        c = receiver.counters
        assert c.dropped["size"] == 3 and c.dropped["non_finite"] == 1 and c.paused == 1 and c.accepted == 1
        assert any(d.paused for d in drains) and newest(drains).source_time_s == 2.0
        assert c.total_dropped == 4 and c.received == 6


def test_a_flood_is_drained_and_the_newest_kept():
    fmt = GenericFormat()
    with PacketReceiver(fmt) as receiver, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sender:
        for k in range(3000):
            sender.sendto(fmt.encode(0.001 * k, STIMULUS), receiver.address)
        sample, start = None, time.monotonic()
        while time.monotonic() - start < 1.0:
            drain = receiver.drain(time.monotonic())
            sample = drain.sample or sample
            if drain.sample is None and sample is not None:
                break
        c = receiver.counters
        assert c.received >= 100 and c.accepted == c.received  # the kernel may drop part of a burst, never reorder
        assert sample.source_time_s == pytest.approx(0.001 * (c.received - 1), abs=0.5)
        assert c.capped_drains == 0
