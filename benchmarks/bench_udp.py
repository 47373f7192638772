"""Round trip of the UDP controller link on loopback, alone (no plant).

Run from the repository root::

    python benchmarks/bench_udp.py [round_trips]

Two servers, each in its own process (as in a real set-up, no shared interpreter lock):

* ``echo``: a bare Python UDP echo of the 100-byte datagram, the floor of the kernel's
  loopback and Python's socket calls;
* ``pid``: ``msds controller-server`` (the project's PID behind the protocol), driven
  through :class:`scenarios.cosim.udp.controller_handle.UDPControllerHandle` exactly as the
  master drives it: one ``do_step`` per round trip, the figure is the wall time of the
  call (encode, send, wait, decode, the server's PID sample). Two servers run at once,
  one authenticated (HMAC-SHA256 under a key from ``MSDS_UDP_KEY``), one ``--insecure``;
  the steps alternate between them, so both see the same machine load. The cost of
  authentication is the difference of their medians (and their ratio);
* ``protocol``: a round trip without sockets, in process: the plant's encode, the
  server's :meth:`ControllerResponder.handle` (its MAC check, the PID sample, the
  answer's MAC) and the plant's decode, with and without a key, alternating; and
  encoding and decoding one datagram alone. On a loaded machine the socket round trips
  above are dominated by scheduling; these are the CPU cost of the MAC.

Prints, per server, the median, 90th, 99th and 99.9th percentile and the maximum (µs)
over ``round_trips`` (default 20000) after 500 for warming up, and the share above the
100 µs step of a 10 kHz loop.
"""

from __future__ import annotations

import os
import secrets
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
from scenarios.cosim.udp.controller_server import ControllerResponder  # noqa: E402
from scenarios.cosim.udp.link import (  # noqa: E402
    DATAGRAM_BYTES,
    KIND_INIT,
    KIND_SAMPLE,
    Datagram,
    LinkAuthenticator,
    decode,
    encode,
    encode_into,
)
from scenarios.cosim.udp.link_key import KEY_ENV  # noqa: E402
from scenarios.runs.scenario_file import load_scenario  # noqa: E402
from scenarios.runs.units_setup import server_parameters  # noqa: E402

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
    return (f"{name:<7} n={values_ns.size}: median {q[0]:.1f}, p90 {q[1]:.1f}, p99 {q[2]:.1f}, "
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


def _start_server(env: dict[str, str], *args: str) -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "scenarios.cli.main", "controller-server", "--port", "0", *args],
        cwd=ROOT, stdout=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline()
    return proc, int(line.split("udp://127.0.0.1:")[1].split()[0])


def bench_pid(n: int) -> dict[str, tuple[np.ndarray, dict]]:
    """Wall time (ns) of ``do_step`` against two ``msds controller-server`` processes, one
    authenticated and one ``--insecure``, the steps alternating between them."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), KEY_ENV: secrets.token_hex(32)}
    servers = {"pid+mac": _start_server(env), "pid": _start_server(env, "--insecure")}
    os.environ[KEY_ENV] = env[KEY_ENV]  # the plant's end reads the same key
    handles = {}
    try:
        for name, (_, port) in servers.items():
            handle = UDPControllerHandle("controller", UDPControllerSettings(
                "127.0.0.1", port, timeout_s=1.0, init_timeout_s=10.0,
                insecure=name == "pid"), n + WARM_UP + 1)
            handles[name] = handle
            handle.real[:6] = 1e-5
            handle.start(0.0)
            handle.exit_initialization()
        h = 1e-4
        times = {name: np.zeros(n + WARM_UP, dtype=np.int64) for name in handles}
        for k in range(n + WARM_UP):
            for name, handle in handles.items():
                t0 = time.perf_counter_ns()
                handle.do_step(k * h, h)
                times[name][k] = time.perf_counter_ns() - t0
        return {name: (times[name][WARM_UP:], handles[name].report()) for name in handles}
    finally:
        for handle in handles.values():
            handle.close()
        for proc, _ in servers.values():
            proc.terminate()
            proc.wait(timeout=10)
            proc.stdout.close()


def bench_protocol(n: int) -> dict[str, float]:
    """Median ns of a round trip without sockets (encode, the server's handle, decode)
    and of encoding and of decoding one datagram, with and without a key."""
    values = [1e-5, -2e-5, 3e-5, 0.0, 1e-6, -1e-6]
    parameters = server_parameters(load_scenario(None))
    ends = {}
    for label, key in (("keyed", secrets.token_bytes(32)), ("no key", None)):
        auth = LinkAuthenticator(key)
        responder = ControllerResponder(parameters, key)
        responder.handle(encode(Datagram(KIND_INIT, 1, 0, 0.0, 0.0, tuple(values)), auth), "p")
        ends[label] = (auth, responder)
    buffer = bytearray(DATAGRAM_BYTES)
    trip = {label: np.zeros(n, dtype=np.int64) for label in ends}
    enc = {label: np.zeros(n, dtype=np.int64) for label in ends}
    dec = {label: np.zeros(n, dtype=np.int64) for label in ends}
    for k in range(n):
        for label, (auth, responder) in ends.items():
            t0 = time.perf_counter_ns()
            encode_into(buffer, KIND_SAMPLE, 1, k + 1, k * 1e-4, 1e-4, values, auth)
            t1 = time.perf_counter_ns()
            answer = responder.handle(buffer, "p")
            t2 = time.perf_counter_ns()
            decode(answer, auth)
            t3 = time.perf_counter_ns()
            trip[label][k], enc[label][k], dec[label][k] = t3 - t0, t1 - t0, t3 - t2
    out = {}
    for label in ends:
        out[f"round trip, {label}"] = float(np.median(trip[label]))
        out[f"encode, {label}"] = float(np.median(enc[label]))
        out[f"decode, {label}"] = float(np.median(dec[label]))
    return out


def main(n: int = 20000) -> None:
    print(f"UDP controller link on loopback, {n} round trips each (+{WARM_UP} warm-up), "
          f"{DATAGRAM_BYTES}-byte datagrams")
    print(_line("echo", bench_echo(n)))
    runs = bench_pid(n)
    for name, (times, report) in runs.items():
        print(_line(name, times))
        rtt = report["round_trip_us"]
        print(f"      (the handle's own send-to-answer times: median {rtt['median']:.1f}, p99 "
              f"{rtt['p99']:.1f}, max {rtt['max']:.1f} us; timeouts {report['timeouts']}, "
              f"stale {report['stale']}, malformed {report['malformed']}, wrong MAC "
              f"{report['bad_mac']}; authenticated {report['authenticated']})")
    keyed, bare = (float(np.median(runs[name][0])) / 1e3 for name in ("pid+mac", "pid"))
    print(f"authentication: median round trip {keyed:.1f} us with the MAC, {bare:.1f} us "
          f"without: +{keyed - bare:.1f} us, ratio {keyed / bare:.3f}")
    cost = bench_protocol(n)
    print("without sockets (median ns): " + ", ".join(f"{k} {v:.0f}" for k, v in cost.items()))
    keyed, bare = cost["round trip, keyed"] / 1e3, cost["round trip, no key"] / 1e3
    print(f"authentication without sockets: {keyed:.1f} us with the MAC, {bare:.1f} us "
          f"without: +{keyed - bare:.1f} us, ratio {keyed / bare:.3f}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
