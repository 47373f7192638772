"""Close the loop over UDP on one machine: the controller as a separate process.

What it shows: the hardware-in-the-loop link without the hardware.
``scenarios/fig10_udp_controller.toml`` is Fig. 10 with ``[units.controller] udp =
"127.0.0.1:9750"``: every macro step the plant sends the six journal displacements (m)
and waits for the six control currents (A), each datagram authenticated with a key
both ends share. Here the project's own PID plays the controller board:

1. ``msds controller-key OUT/link.key``: a new key file (mode 0600), unless one is there;
2. ``msds controller-server --port P --scenario ... --key-file OUT/link.key``: the PID
   behind the link, started as a child process; the script waits for its "listening"
   line (``--port 0``: any free port, read from that line);
3. :func:`scenarios.run` of the scenario, its ``[units.controller]`` pointed at that
   port and key with :func:`dataclasses.replace` (the natively stepped plant, not paced:
   ``msds run ... --realtime`` paces it to the wall clock, see the hardware-in-the-loop
   guide);
4. the server stopped with SIGINT (its "stopped after ..." line printed);
5. the same scenario with the built-in controller, for comparison: the server computes
   what the built-in controller computes, so without a timeout on the link the two
   records agree bit for bit (the printed difference is 0). A step whose answer came
   later than ``udp_timeout_s`` (5 ms here; a busy machine) held the last currents
   instead: the records then differ from that step on, and the line says how many.

The commands are run as ``python -m scenarios.cli.main ...`` with this script's Python,
which is ``msds ...`` of the same installation.

Run it (from the project folder, or anywhere with ``msds-cosim`` installed)::

    python examples/udp_controller_loopback.py                     # 10 s of Fig. 10, NMCM
    python examples/udp_controller_loopback.py --stop-time-s 0.5 --port 0 --out out/try

Output: ``OUT/udp/`` (the summary's ``links`` has the link's counters and round-trip
times) and ``OUT/builtin/`` (OUT default ``out/example_udp``). 10 s is 400,000 steps,
each a round trip through Python's sockets at both ends (about 50-100 us on loopback):
about 1 min on two cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.resources
import re
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from scenarios import Scenario, load_scenario, run

#: ``msds`` of this script's Python.
MSDS = (sys.executable, "-m", "scenarios.cli.main")
#: The server's line once it listens (its address).
LISTENING = re.compile(r"listening on udp://(?P<host>[^\s]+):(?P<port>\d+)")


def start_server(scenario_file: Path, port: int, key_file: Path,
                 timeout_s: float = 120.0) -> tuple[subprocess.Popen[str], int]:
    """Start ``msds controller-server`` on 127.0.0.1 and wait until it listens; returns the
    process and its port."""
    server = subprocess.Popen(
        [*MSDS, "controller-server", "--host", "127.0.0.1", "--port", str(port),
         "--scenario", str(scenario_file), "--key-file", str(key_file)],
        stdout=subprocess.PIPE, text=True)
    assert server.stdout is not None
    deadline = time.monotonic() + timeout_s
    with selectors.DefaultSelector() as waiting:
        waiting.register(server.stdout, selectors.EVENT_READ)
        while time.monotonic() < deadline and server.poll() is None:
            if not waiting.select(timeout=0.5):
                continue
            line = server.stdout.readline()
            print(line.rstrip())
            found = LISTENING.search(line)
            if found:
                return server, int(found["port"])
    server.kill()
    server.wait()
    raise RuntimeError(f"msds controller-server did not start listening within {timeout_s:g} s "
                       f"(exit status {server.returncode})")


def stop_server(server: subprocess.Popen[str]) -> None:
    """End the server as Ctrl-C does and print its last lines."""
    server.send_signal(signal.SIGINT)
    try:
        rest, _ = server.communicate(timeout=30.0)
    except subprocess.TimeoutExpired:
        server.kill()
        rest, _ = server.communicate()
    print(rest.rstrip())


def over_link(scenario: Scenario, port: int, key_file: Path,
              timeout_s: float | None) -> Scenario:
    """The scenario with its UDP controller at 127.0.0.1:``port``, keyed by ``key_file``,
    waiting at most ``timeout_s`` (s; None: the scenario's) for a step's answer."""
    unit = scenario.units["controller"]
    if unit.udp is None:
        raise ValueError(f"{scenario.source}: units.controller: expected udp = \"host:port\"")
    udp = dataclasses.replace(unit.udp, host="127.0.0.1", port=port,
                              key_file=key_file.resolve(), insecure=False)
    if timeout_s is not None:
        udp = dataclasses.replace(udp, timeout_s=timeout_s)
    return dataclasses.replace(
        scenario, units={**scenario.units, "controller": dataclasses.replace(unit, udp=udp)})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", type=Path,
                        help="scenario TOML with [units.controller] udp (default: the "
                             "package's fig10_udp_controller.toml)")
    parser.add_argument("--port", type=int, default=9750,
                        help="the server's UDP port on 127.0.0.1 (default 9750; 0: any free)")
    parser.add_argument("--stop-time-s", type=float,
                        help="end time of the runs (s); default the scenario's (10 s)")
    parser.add_argument("--udp-timeout-s", type=float,
                        help="longest wait for a step's answer (s); default the scenario's "
                             "udp_timeout_s (5 ms)")
    parser.add_argument("--no-compare", action="store_true",
                        help="do not run the built-in controller for comparison")
    parser.add_argument("--out", type=Path, default=Path("out/example_udp"),
                        help="output folder (default out/example_udp)")
    args = parser.parse_args(argv)

    source = Path(str(args.scenario or
                      importlib.resources.files("scenarios") / "fig10_udp_controller.toml"))
    scenario = load_scenario(source)
    if args.stop_time_s is not None:
        simulation = dataclasses.replace(scenario.simulation, stop_time_s=args.stop_time_s)
        scenario = dataclasses.replace(scenario, simulation=simulation)
    args.out.mkdir(parents=True, exist_ok=True)
    key_file = args.out / "link.key"
    if not key_file.exists():
        subprocess.run([*MSDS, "controller-key", str(key_file)], check=True)

    server, port = start_server(source, args.port, key_file)
    try:
        linked = over_link(scenario, port, key_file, args.udp_timeout_s)
        result = run(linked, args.out / "udp", backend="native")
    finally:
        stop_server(server)
    for model in result:
        link = model.summary["links"]["controller"]
        print(f"{model.amb_model} over udp://127.0.0.1:{port}: "
              f"{model.summary['verdict']['status']}; sent {link['sent']}, received "
              f"{link['received']}, timeouts {link['timeouts']}, wrong MAC {link['bad_mac']}; "
              f"round trip median {link['round_trip_us']['median'] or 0.0:.0f} us")
    if args.no_compare:
        return 0
    builtin = run(dataclasses.replace(scenario, units={}), args.out / "builtin",
                  backend="native")
    for model in result:
        reference = builtin[model.amb_model]
        difference = max(np.abs(model.channel(name) - reference.channel(name)).max()
                         for name in model.channels if name.startswith("controller.i_"))
        print(f"{model.amb_model}: max |udp - built-in| of the control currents "
              f"{difference:.3e} A")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
