"""Round trip of the UDP controller link on loopback, alone (no plant).

Run from the repository root::

    python benchmarks/bench_udp.py [round_trips]

Two servers, each in its own process (as in a real set-up, no shared interpreter lock):

* ``echo``: a bare Python UDP echo of the 80-byte datagram, the floor of the kernel's
  loopback and Python's socket calls;
* ``pid``: ``msds controller-server`` (the project's PID behind the protocol), driven
  through :class:`scenarios.cosim.udp.controller_handle.UDPControllerHandle` exactly as the
  master drives it: one ``do_step`` per round trip, the figure is the wall time of the
  call (encode, send, wait, decode, the server's PID sample).

Prints, per server, the median, 90th, 99th and 99.9th percentile and the maximum (µs)
over ``round_trips`` (default 20000) after 500 for warming up, and the share above the
100 µs step of a 10 kHz loop.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scenarios.cosim.udp.controller_handle import (  # noqa: E402
    UDPControllerHandle,
    UDPControllerSettings,
)
from scenarios.cosim.udp.link import DATAGRAM_BYTES  # noqa: E402

WARM_UP = 500
QUANTILES = (0.5, 0.9, 0.99, 0.999, 1.0)

_ECHO = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1], flush=True)
buf = bytearray(2048)
while True:
    n, peer = s.recvfrom_into(buf)
    if n == 1:
        break
    s.sendto(memoryview(buf)[:n], peer)
"""


def _line(name: str, values_ns: np.ndarray) -> str:
    q = np.quantile(values_ns, QUANTILES) / 1e3
    over = 100.0 * np.count_nonzero(values_ns > 100_000) / values_ns.size
    return (f"{name:<5} n={values_ns.size}: median {q[0]:.1f}, p90 {q[1]:.1f}, p99 {q[2]:.1f}, "
            f"p99.9 {q[3]:.1f}, max {q[4]:.1f} us; {over:.2f} % above 100 us")


def bench_echo(n: int) -> np.ndarray:
    """Round trips (ns) of a bare echo server in a subprocess."""
    proc = subprocess.Popen([sys.executable, "-c", _ECHO], stdout=subprocess.PIPE, text=True)
    try:
        port = int(proc.stdout.readline())
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.connect(("127.0.0.1", port))
            sock.settimeout(5.0)
            out, buf = bytes(DATAGRAM_BYTES), bytearray(2048)
            times = np.zeros(n + WARM_UP, dtype=np.int64)
            for k in range(times.size):
                t0 = time.perf_counter_ns()
                sock.send(out)
                sock.recv_into(buf)
                times[k] = time.perf_counter_ns() - t0
            sock.send(b"x")
        return times[WARM_UP:]
    finally:
        proc.wait(timeout=10) if proc.poll() is None else None
        proc.stdout.close()


def bench_pid(n: int) -> tuple[np.ndarray, dict]:
    """Wall time (ns) of ``do_step`` against ``msds controller-server`` in a subprocess."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "scenarios.cli.main", "controller-server", "--port", "0"],
        cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        port = int(line.split("udp://127.0.0.1:")[1].split()[0])
        handle = UDPControllerHandle(
            "controller", UDPControllerSettings("127.0.0.1", port, timeout_s=1.0,
                                                init_timeout_s=10.0), n + WARM_UP + 1)
        try:
            handle.real[:6] = 1e-5
            handle.start(0.0)
            handle.exit_initialization()
            h = 1e-4
            times = np.zeros(n + WARM_UP, dtype=np.int64)
            for k in range(times.size):
                t0 = time.perf_counter_ns()
                handle.do_step(k * h, h)
                times[k] = time.perf_counter_ns() - t0
            report = handle.report()
        finally:
            handle.close()
        return times[WARM_UP:], report
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        proc.stdout.close()


def main(n: int = 20000) -> None:
    print(f"UDP controller link on loopback, {n} round trips each (+{WARM_UP} warm-up), "
          f"{DATAGRAM_BYTES}-byte datagrams")
    print(_line("echo", bench_echo(n)))
    times, report = bench_pid(n)
    print(_line("pid", times))
    rtt = report["round_trip_us"]
    print(f"      (the handle's own send-to-answer times: median {rtt['median']:.1f}, p99 "
          f"{rtt['p99']:.1f}, max {rtt['max']:.1f} us; timeouts {report['timeouts']}, stale "
          f"{report['stale']}, malformed {report['malformed']})")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
