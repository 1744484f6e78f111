#!/usr/bin/env python3
"""The paper's PI as a longwall controller in another process (`controller.kind = "external"`).

Serves the request-response service of every support of a face on one channel: each tick a
support sends its input (`longwall::ExternalRequest.v1`) and waits for the command and estimate
it applies (`longwall::ExternalAnswer.v1`). The law is `control::pi` written again, with the
same floating-point operations in the same order, so its trace equals `--controller pi`'s bit
for bit:

    e = r - y;  candidate = integral + e*dt;  raw = kp*e + ki*candidate
    u = clamp(raw, -limit, limit);  the integral takes candidate unless u was limited in e's direction

Outside its push (`active` = 0) the valve is centred. It publishes z = (y, 0, 0, 0), Phi = 0.

    python3 examples/python/controller.py --channel NAME --supports N [--kp 800 --ki 20]
        [--idle-exit S] [--die-at-tick K] [--late-at-tick K --late-ms M]

with a config that says

    [controller]
    kind = "external"
    [controller.external]
    channel = "NAME"

Start it before the face (one process serves run after run: a request of tick 0, or of a tick
before the last one, starts that support's law afresh): every support probes it at start and refuses to start without an
answer within `controller.external.startup_timeout_s`. It serves until it is stopped (Ctrl-C,
SIGTERM), or with `--idle-exit S` until no request came for S seconds after the first one.
docs/custom.md ("A controller in another process") gives the layouts and who opens what.
Needs the `iceoryx2` package of the same version as the Rust crate (0.10.0).
"""

import argparse
import ctypes
import math
import os
import signal
import sys
import time

import iceoryx2 as iox2


class ExternalRequest(ctypes.Structure):
    """`longwall::ExternalRequest.v1` (crates/wire/src/external.rs): 184 bytes, 8-byte aligned."""

    _fields_ = [
        ("support", ctypes.c_uint32),
        ("probe", ctypes.c_uint32),
        ("tick", ctypes.c_uint64),
        ("t_s", ctypes.c_double),
        ("dt_s", ctypes.c_double),
        ("measured_position_m", ctypes.c_double),
        ("reference", ctypes.c_double * 4),
        ("active", ctypes.c_uint32),
        ("takeover", ctypes.c_uint32),
        ("last_command_v", ctypes.c_double),
        ("blend_ticks", ctypes.c_uint32),
        ("neighbours_present", ctypes.c_uint32),
        ("neighbour_z", (ctypes.c_double * 5) * 2),
        ("command_limit_v", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        return "longwall::ExternalRequest.v1"


class ExternalAnswer(ctypes.Structure):
    """`longwall::ExternalAnswer.v1`: 64 bytes, 8-byte aligned."""

    _fields_ = [
        ("support", ctypes.c_uint32),
        ("saturated", ctypes.c_uint32),
        ("tick", ctypes.c_uint64),
        ("command_v", ctypes.c_double),
        ("z", ctypes.c_double * 4),
        ("phi_hat", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        return "longwall::ExternalAnswer.v1"


def sign(x: float) -> float:
    """Rust's f64::signum: +1 for +0 and positive, -1 for -0 and negative."""
    return math.copysign(1.0, x)


class Pi:
    """`control::pi::Pi`, step for step."""

    def __init__(self, kp: float, ki: float):
        self.kp, self.ki = kp, ki
        self.integral = 0.0

    def step(self, r: ExternalRequest) -> ExternalAnswer:
        y = r.measured_position_m
        a = ExternalAnswer(support=r.support, tick=r.tick, phi_hat=0.0)
        a.z[0] = y
        if not r.active:
            a.command_v = 0.0
            return a
        e = r.reference[0] - y
        candidate = self.integral + e * r.dt_s
        raw = self.kp * e + self.ki * candidate
        limit = r.command_limit_v
        u = min(max(raw, -limit), limit)
        saturated = u != raw
        if not (saturated and sign(raw) == sign(e)):
            self.integral = candidate
        a.command_v = u
        a.saturated = int(saturated)
        return a


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--channel", required=True, help="controller.external.channel of the config")
    p.add_argument("--supports", type=int, required=True, help="how many supports to serve")
    p.add_argument("--kp", type=float, default=800.0, help="V/m (the paper's 800)")
    p.add_argument("--ki", type=float, default=20.0, help="V/(m s) (the paper's 20)")
    p.add_argument("--idle-exit", type=float, default=0.0, help="exit after S s without requests")
    p.add_argument(
        "--die-at-tick",
        type=int,
        default=-1,
        help="a drill: SIGKILL this process when a request of this tick arrives",
    )
    p.add_argument(
        "--late-at-tick",
        type=int,
        default=-1,
        help="a drill: answer the requests of this tick --late-ms late",
    )
    p.add_argument("--late-ms", type=float, default=20.0)
    args = p.parse_args()

    stop = []
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.append(True))

    config = iox2.config.global_config()
    # The channel's files, apart from any face's: `iox2_lw_ext-<channel>_`.
    config.global_cfg.prefix = iox2.FileName.new(f"iox2_lw_ext-{args.channel}_")
    node = (
        iox2.NodeBuilder.new()
        .config(config)
        .name(iox2.NodeName.new(f"longwall/ext-{args.channel}/controller"))
        .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
        .create(iox2.ServiceType.Ipc)
    )
    servers = []
    for j in range(args.supports):
        name = iox2.ServiceName.new(f"longwall-ext/{args.channel}/support/{j}")
        service = (
            node.service_builder(name)
            .request_response(ExternalRequest, ExternalAnswer)
            .open_or_create()
        )
        servers.append(service.server_builder().create())
    laws = [Pi(args.kp, args.ki) for _ in range(args.supports)]
    last_tick = [0] * args.supports
    print(f"serving {args.supports} supports on channel {args.channel}", file=sys.stderr, flush=True)

    last_request = None
    while not stop:
        served = False
        for j, server in enumerate(servers):
            active = server.receive()
            if active is None:
                continue
            served = True
            if not active.is_connected:
                # In real time a support gives up on a late answer and asks afresh: skip what
                # no one waits for any more.
                active.delete()
                continue
            request = active.payload().contents
            if request.tick == args.die_at_tick and not request.probe:
                os.kill(os.getpid(), signal.SIGKILL)
            if request.tick == args.late_at_tick and not request.probe:
                time.sleep(args.late_ms / 1e3)
            if request.probe:
                answer = ExternalAnswer(support=request.support, tick=request.tick)
            else:
                if request.tick == 0 or request.tick < last_tick[j]:
                    # A new run (its first tick, or a tick before the last one seen: in real
                    # time tick 0 may have been skipped) starts the law afresh. A restarted
                    # support takes over mid-run and keeps what the law holds.
                    laws[j] = Pi(args.kp, args.ki)
                last_tick[j] = request.tick
                answer = laws[j].step(request)
            active.loan_uninit().write_payload(answer).send()
            active.delete()
        now = time.monotonic()
        if served:
            last_request = now
        elif args.idle_exit > 0 and last_request is not None and now - last_request > args.idle_exit:
            break
        else:
            time.sleep(0.00002)
    for server in servers:
        server.delete()
    return 0


if __name__ == "__main__":
    sys.exit(main())
