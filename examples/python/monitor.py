#!/usr/bin/env python3
"""Live view of a running longwall face, over iceoryx2 from Python.

Reads the face's description (how many supports, the control period, the config fingerprint
and the run id), then subscribes to the `command` service of one or more supports of a
running face (`longwall run --face NAME ...`) and prints the estimate each command carries as
it arrives.

    python3 examples/python/monitor.py --face NAME [--supports 0,1,2] [--samples N]

What a client must know (docs/architecture.md has the message layouts):
- every longwall face keeps its iceoryx2 files under the prefix `iox2_lw_<face>_`; use the same
  prefix, or you see no services;
- *open* the face's services, never `open_or_create` them: a client that creates a service first
  fixes its limits, and the face then cannot start;
- a client that reads too slowly misses ticks without notice: each subscriber buffers 4 samples
  and the publisher overwrites the oldest (safe overflow), so compare ticks to see gaps;
- in this Python package a received slice's `len()` is in bytes, not in elements;
- after the last tick each support publishes one more command, status 3 (stopping): not a tick
  of the run. This monitor takes it as the end and detaches before `longwall run` removes the
  face's files (a client still attached then gets "The static storage was already removed"
  messages from the package: harmless, but alarming).
Needs the `iceoryx2` package of the same version as the Rust crate (0.10.0):
`pip install iceoryx2==0.10.0`.
"""

import argparse
import ctypes
import math
import sys
import time

import iceoryx2 as iox2


class Header(ctypes.Structure):
    """`longwall::Header.v1`: what every message starts with (40 bytes)."""

    _fields_ = [
        ("protocol", ctypes.c_uint32),
        ("support", ctypes.c_uint32),
        ("fingerprint", ctypes.c_uint64),
        ("run", ctypes.c_uint64),
        ("tick", ctypes.c_uint64),
        ("t_s", ctypes.c_double),
    ]


class Command(ctypes.Structure):
    """`longwall::Command.v4` (crates/wire/src/messages/layout.rs): a support's valve command with the
    estimate it was computed from; 136 bytes, 8-byte aligned."""

    _fields_ = [
        ("header", Header),
        ("command_v", ctypes.c_double),
        ("z", ctypes.c_double * 4),
        ("phi_hat", ctypes.c_double),
        ("reference_m", ctypes.c_double),
        ("planned_m", ctypes.c_double),
        ("bend_rad", ctypes.c_double),
        ("plan_time_s", ctypes.c_double),
        ("status", ctypes.c_uint32),
        ("degradation", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("neighbour_stale", ctypes.c_uint32),
    ]

    ACTIVE = 1
    DEGRADED = 2
    HOLDING = 4
    # status: the support's safe state said on the wire as it leaves (after the last tick).
    STOPPING = 3

    @staticmethod
    def type_name() -> str:
        return "longwall::Command.v4"


class FaceDescription(ctypes.Structure):
    """`longwall::FaceDescription.v2`: what the face is, with its conveyor (88 bytes; NaN where
    the face has no pan chain, no rating or no drag share), published once by the plant."""

    _fields_ = [
        ("protocol", ctypes.c_uint32),
        ("supports", ctypes.c_uint32),
        ("fingerprint", ctypes.c_uint64),
        ("run", ctypes.c_uint64),
        ("dt_control_s", ctypes.c_double),
        ("ticks", ctypes.c_uint64),
        ("plant_pid", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("pan_length_m", ctypes.c_double),
        ("free_angle_rad", ctypes.c_double),
        ("stop_stiffness_n_m_per_rad", ctypes.c_double),
        ("rated_connector_load_n", ctypes.c_double),
        ("drag_limit_n", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        return "longwall::FaceDescription.v2"


assert ctypes.sizeof(FaceDescription) == 88
assert ctypes.sizeof(Header) == 40 and ctypes.sizeof(Command) == 136 and ctypes.alignment(Command) == 8


def face_node(face: str):
    config = iox2.config.global_config()
    config.global_cfg.prefix = iox2.FileName.new(f"iox2_lw_{face}_")
    return iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)


def describe(node, face: str, timeout: float):
    """The face's description (the service keeps it for late subscribers), or None."""
    name = iox2.ServiceName.new(f"longwall/{face}/face")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            service = node.service_builder(name).publish_subscribe(FaceDescription).open()
        except Exception:
            time.sleep(0.05)
            continue
        subscriber = service.subscriber_builder().create()
        while time.monotonic() < deadline:
            sample = subscriber.receive()
            if sample is not None:
                return sample.payload().contents
            time.sleep(0.01)
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--face", required=True, help="the face name given to `longwall run --face`")
    parser.add_argument("--supports", default="", help="comma-separated support ids (default: every support of the face)")
    parser.add_argument("--samples", type=int, default=0, help="stop after this many estimates (0: run until Ctrl-C)")
    parser.add_argument("--timeout", type=float, default=30.0, help="give up after this many seconds without data")
    args = parser.parse_args()

    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = face_node(args.face)
    face = describe(node, args.face, args.timeout)
    if face is None:
        print(f"no description of face `{args.face}`: is it running?", file=sys.stderr)
        return 1
    print(f"# face {args.face}: {face.supports} supports, dt {face.dt_control_s} s, {face.ticks} ticks, "
          f"fingerprint {face.fingerprint:016x}, run {face.run:016x}, plant pid {face.plant_pid}", flush=True)
    supports = [int(s) for s in args.supports.split(",") if s.strip()] or list(range(face.supports))
    if any(j >= face.supports for j in supports):
        print(f"face `{args.face}` has supports 0..{face.supports - 1}", file=sys.stderr)
        return 1
    subscribers = {}
    for j in supports:
        name = iox2.ServiceName.new(f"longwall/{args.face}/support/{j}/command")
        service = node.service_builder(name).publish_subscribe(Command).open()
        subscribers[j] = service.subscriber_builder().create()

    seen = 0
    ended = set()
    last_data = time.monotonic()
    print("support tick t_s z1_m z2_mps z3_mps2 z4_mps3 phi_hat u_v planned_m active degraded holding", flush=True)
    try:
        while args.samples == 0 or seen < args.samples:
            got = False
            for j, subscriber in subscribers.items():
                while True:
                    sample = subscriber.receive()
                    if sample is None:
                        break
                    e = sample.payload().contents
                    got = True
                    h = e.header
                    if e.status == Command.STOPPING or h.tick >= face.ticks:
                        ended.add(j)
                        continue
                    seen += 1
                    values = [h.t_s, *e.z, e.phi_hat, e.command_v, e.planned_m]
                    if not all(math.isfinite(v) for v in values):
                        print(f"support {j}: non-finite estimate at tick {h.tick}", file=sys.stderr)
                        return 1
                    print(f"{h.support} {h.tick} {h.t_s:.3f} {e.z[0]:.6f} {e.z[1]:.5f} {e.z[2]:.4f} {e.z[3]:.2f} {e.phi_hat:.2f} {e.command_v:.4f} {e.planned_m:.6f} "
                          f"{int(bool(e.flags & Command.ACTIVE))} {int(bool(e.flags & Command.DEGRADED))} "
                          f"{int(bool(e.flags & Command.HOLDING))}", flush=True)
                    if args.samples and seen >= args.samples:
                        return 0
            if len(ended) == len(subscribers):
                print(f"# face {args.face} ended: every support stopping; detached", flush=True)
                return 0
            now = time.monotonic()
            if got:
                last_data = now
            elif now - last_data > args.timeout:
                print(f"no estimates for {args.timeout} s: is face `{args.face}` running?", file=sys.stderr)
                return 1
            else:
                node.wait(iox2.Duration.from_millis(5))
    except iox2.NodeWaitFailure:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
