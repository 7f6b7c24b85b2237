#!/usr/bin/env python3
"""Read glance slip states from Python with the iceoryx2 Python binding (PyPI `iceoryx2==0.10.0`).

    python3 slip_reader.py [--prefix PREFIX] [-n N]

Attaches to the glance instance with service prefix PREFIX (default "glance"), waits for N slip
states (default 300) on ``<PREFIX>/slip/state`` and prints one line per state,
``<seq> <margin> <status flags, hex>``, then a summary on stderr. Every state is validated with
the rules of ``glance_ipc::Validate`` for ``SlipState`` (``check`` below); one that fails is
reported, counted and skipped, never printed. Exit status: 0 if N states with
consecutive sequence numbers arrived, 1 if states were missed (sequence gaps) or stopped
arriving, 2 on a usage or iceoryx2 error.

``--layout`` prints the offset and size of every field instead (the glance-c tests compare them
with the Rust definition).

The service is opened as glance's own processes open it (``glance_ipc::qos``): payload type
``glance::SlipState`` (iceoryx2 compares its name, size and alignment with the Rust
publisher's), no user header, safe overflow, the stream QoS below. Each data service has an
event service of the same name that the publisher notifies after every sample; this reader
sleeps on it.
"""

import argparse
import ctypes
import math
import sys
import time

import iceoryx2 as iox2

# glance_ipc::qos: Qos::STREAM and the service limits. A service is created by whichever process
# opens it first, so every participant must ask for the same settings.
# SlipState is a small message: SMALL_MESSAGE_BUFFER (Qos::buffer_for).
SUBSCRIBER_BUFFER = 64
HISTORY = 1
MAX_SUBSCRIBERS = 32
MAX_PUBLISHERS = 4
MAX_NODES = 64

# glance_ipc::SCHEMA_VERSION
SCHEMA_VERSION = 1

# glance_ipc::SlipStatus::ALL and STALE_WRENCH; SlipMode values 0..=2.
STATUS_ALL = (1 << 7) - 1
STALE_WRENCH = 1 << 0
MAX_MODE = 2

FIRST_TIMEOUT_S = 10.0
NEXT_TIMEOUT_S = 1.0


class Header(ctypes.Structure):
    """glance_ipc::Header: sequence number, monotonic stamps (ns), schema version."""

    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("stamp_ns", ctypes.c_uint64),
        ("source_stamp_ns", ctypes.c_uint64),
        ("schema_version", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name of the Rust definition."""
        return "glance::Header"


class SlipState(ctypes.Structure):
    """glance_ipc::SlipState: the slip boundary and the margin of the measured wrench to it."""

    _fields_ = [
        ("header", Header),
        ("wrench_seq", ctypes.c_uint64),
        ("grasp_seq", ctypes.c_uint64),
        ("f_slip_mean", ctypes.c_double),
        ("f_slip_lower", ctypes.c_double),
        ("tau_slip_mean", ctypes.c_double),
        ("tau_slip_lower", ctypes.c_double),
        ("f_t", ctypes.c_double),
        ("tau_n", ctypes.c_double),
        ("margin", ctypes.c_double),
        ("mode", ctypes.c_uint32),
        ("status", ctypes.c_uint32),  # glance_ipc::SlipStatus, a u32 newtype
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name of the Rust definition (``#[type_name]``)."""
        return "glance::SlipState"


def layout_lines():
    """``<field> <offset> <size>`` for every field, header fields as ``header.<field>``."""
    lines = []
    for name, ctype in SlipState._fields_:
        field = getattr(SlipState, name)
        lines.append(f"{name} {field.offset} {field.size}")
        if ctype is Header:
            for hname, _ in Header._fields_:
                hfield = getattr(Header, hname)
                lines.append(f"header.{hname} {field.offset + hfield.offset} {hfield.size}")
    lines.append(f"sizeof {ctypes.sizeof(SlipState)} {ctypes.alignment(SlipState)}")
    return lines


def check(state: "SlipState"):
    """Why ``state`` breaks the rules of ``glance_ipc::Validate`` for ``SlipState``, or None.

    The same rules as the Rust receivers: the schema version, only defined flags and modes,
    values finite or NaN (absent) within physical limits, and a margin only beside a fresh
    wrench (then f_t and tau_n are finite).
    """
    if state.header.schema_version != SCHEMA_VERSION:
        return f"schema version {state.header.schema_version}, this reader knows {SCHEMA_VERSION}"
    if state.status & ~STATUS_ALL:
        return f"unknown status flags 0x{state.status & ~STATUS_ALL:x}"
    if state.mode > MAX_MODE:
        return f"unknown slip mode {state.mode}"
    for field, limit in [
        ("f_slip_mean", 1e4),
        ("f_slip_lower", 1e4),
        ("tau_slip_mean", 1e3),
        ("tau_slip_lower", 1e3),
        ("f_t", 1e4),
        ("tau_n", 1e3),
        ("margin", 1e12),
    ]:
        v = getattr(state, field)
        if not math.isnan(v) and not abs(v) <= limit:
            return f"{field} = {v} beyond ±{limit:g}"
    if not math.isnan(state.margin):
        if state.status & STALE_WRENCH:
            return "a margin beside status STALE"
        if math.isnan(state.f_t) or math.isnan(state.tau_n):
            return "a margin without the wrench it came from"
    return None


class SlipReader:
    """A subscriber of ``<prefix>/slip/state`` and the listener of its event service."""

    def __init__(self, prefix: str):
        name = iox2.ServiceName.new(f"{prefix}/slip/state")
        self.node = (
            iox2.NodeBuilder.new()
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        service = (
            self.node.service_builder(name)
            .publish_subscribe(SlipState)
            .enable_safe_overflow(True)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .history_size(HISTORY)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_publishers(MAX_PUBLISHERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
        )
        self.subscriber = service.subscriber_builder().create()
        event = (
            self.node.service_builder(name)
            .event()
            .max_notifiers(MAX_PUBLISHERS * 2)
            .max_listeners(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .open_or_create()
        )
        self.listener = event.listener_builder().create()

    def receive(self):
        """The next queued state (a copy), or None."""
        sample = self.subscriber.receive()
        if sample is None:
            return None
        state = SlipState()
        ctypes.memmove(ctypes.byref(state), sample.payload_ptr, ctypes.sizeof(SlipState))
        sample.delete()  # hand the shared-memory chunk back at once
        return state

    def wait(self, timeout_s: float):
        """The next state in order, sleeping on the event listener up to ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while True:
            state = self.receive()
            if state is not None:
                return state
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self.listener.timed_wait(iox2.Duration.from_secs_f64(left))

    def close(self):
        """Releases the ports."""
        self.listener.delete()
        self.subscriber.delete()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prefix", default="glance", help="glance service prefix")
    parser.add_argument("-n", type=int, default=300, help="slip states to read (> 0)")
    parser.add_argument("--layout", action="store_true", help="print the field layout and exit")
    args = parser.parse_args()
    if args.layout:
        print("\n".join(layout_lines()))
        return 0
    if args.n <= 0:
        parser.error("-n must be positive")

    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    try:
        reader = SlipReader(args.prefix)
    except Exception as e:  # the binding raises one exception class per iceoryx2 error enum
        print(f"attach to '{args.prefix}': {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    print(
        f"iceoryx2 (Python): reading {args.n} slip states from {args.prefix}/slip/state",
        file=sys.stderr,
    )

    received = gaps = missed = rejected = 0
    last_seq = None
    status = 0
    try:
        while received < args.n:
            timeout = FIRST_TIMEOUT_S if received == 0 else NEXT_TIMEOUT_S
            s = reader.wait(timeout)
            if s is None:
                print(
                    f"no slip state within {timeout:.0f} s after {received} states",
                    file=sys.stderr,
                )
                status = 1
                break
            why = check(s)
            if why is not None:
                # Counted and skipped; the next valid state shows the hole as a gap.
                rejected += 1
                print(f"rejected slip state seq {s.header.seq}: {why}", file=sys.stderr)
                continue
            seq = s.header.seq
            if last_seq is not None and seq != last_seq + 1:
                gaps += 1
                missed += max(seq - last_seq - 1, 0)
                print(f"gap: seq {seq} after {last_seq}", file=sys.stderr)
            last_seq = seq
            received += 1
            print(f"{seq} {s.margin:.6f} 0x{s.status:02x}")
    except Exception as e:
        print(f"reading: {type(e).__name__}: {e}", file=sys.stderr)
        status = 2
    finally:
        reader.close()

    sys.stdout.flush()
    print(
        f"received {received} of {args.n} states, {gaps} gaps ({missed} missed), "
        f"{rejected} rejected",
        file=sys.stderr,
    )
    if status != 0:
        return status
    return 0 if gaps == 0 and rejected == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
