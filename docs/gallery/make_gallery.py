"""Draw the figures of the documentation's gallery (``docs/gallery.md``) once.

Runs, from the repository root, with the project's code of this tree:

* ``msds run`` on the default scenario (paper Fig. 10, both AMB models: about 20 s plus
  the FMU build the first time);
* ``msds run --backend native --realtime`` on a 0.3 s copy of it (the paced run's
  ``realtime_latency.png``);
* ``msds paper`` with the default settings (every figure: 1.5-3 min on 2 idle cores;
  ``--quick`` draws coarse versions in about 40 s, not used here);

then copies every figure the gallery shows into ``docs/gallery/``, downscaled to at most
:data:`MAX_WIDTH_PX` wide and stored as palette PNGs (each well below 300 kB). The runs'
folders go to a temporary folder (``--work DIR`` keeps them). Usage::

    .venv/bin/python docs/gallery/make_gallery.py [--work DIR] [--reuse]

``--reuse`` skips a command whose output folder in ``--work`` is complete already.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
GALLERY = Path(__file__).resolve().parent
#: Widest figure kept (px); the documentation shows them at most about 800 px wide.
MAX_WIDTH_PX = 1000
#: msds run's figures of one AMB model (scenarios/analysis/run_figures.py).
RUN_FIGURES = ("disk1_time_history.png", "orbits.png", "disk1_spectrum.png",
               "amb1_vertical_current.png", "force_current.png")
#: msds paper's own figures (scenarios/studies/paper_results.py), in the paper's order.
PAPER_FIGURES = ("fig05_bearing_capacity.png",
                 "fig13_load_waterfall.png", "fig13_load_waterfall_components.png",
                 "fig14_speed_waterfall.png", "fig14_speed_waterfall_components.png",
                 "fig15_stable_area.png",
                 "fig16a_kp_waterfall.png", "fig16a_kp_waterfall_components.png",
                 "fig16b_kd_waterfall.png", "fig16b_kd_waterfall_components.png",
                 "campbell_closed_loop.png", "runup_nmcm.png", "runup_linear.png")


def msds(*args: str) -> float:
    """Run ``msds ARGS`` with this tree's code; the wall time (s)."""
    code = "import sys; from scenarios.cli.main import main; sys.exit(main(sys.argv[1:]))"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    print("msds", " ".join(args), flush=True)
    subprocess.run([sys.executable, "-c", code, *args, "--no-progress"], cwd=ROOT, env=env,
                   check=True)
    return time.perf_counter() - start


def complete(folder: Path) -> bool:
    """Whether ``folder`` holds a finished msds results folder."""
    manifest = folder / "msds-results.json"
    return manifest.is_file() and json.loads(manifest.read_text()).get("complete", False)


def short_realtime_scenario(work: Path) -> Path:
    """The default scenario, 0.3 s long, for a paced run."""
    text = (ROOT / "scenarios" / "fig10_loaded.toml").read_text()
    data = tomllib.loads(text)
    lines = text.replace('name = "fig10_loaded"', 'name = "fig10_realtime"').splitlines()
    stop = data["simulation"]["stop_time_s"]
    lines = [f"stop_time_s = 0.3  # (was {stop})" if line.startswith("stop_time_s") else line
             for line in lines]
    lines = ['amb_models = ["nmcm"]' if line.startswith("amb_models") else line
             for line in lines]
    path = work / "scenarios" / "fig10_realtime.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def store(source: Path, target: Path) -> int:
    """``source`` downscaled into ``target`` as a palette PNG; its size (bytes)."""
    with Image.open(source) as image:
        image = image.convert("RGB")
        if image.width > MAX_WIDTH_PX:
            height = round(image.height * MAX_WIDTH_PX / image.width)
            image = image.resize((MAX_WIDTH_PX, height), Image.Resampling.LANCZOS)
        image = image.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
        target.parent.mkdir(parents=True, exist_ok=True)
        image.save(target, optimize=True)
    return target.stat().st_size


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work", type=Path, help="folder for the runs (default: temporary)")
    parser.add_argument("--reuse", action="store_true",
                        help="keep a complete results folder in --work instead of running again")
    args = parser.parse_args(argv)
    work = (args.work or Path(tempfile.mkdtemp(prefix="msds_gallery_"))).resolve()
    work.mkdir(parents=True, exist_ok=True)
    times = {}
    jobs = {
        "run": (work / "run", ("run", "--out", str(work / "run"))),
        "realtime": (work / "realtime", ("run", str(short_realtime_scenario(work)),
                                         "--backend", "native", "--realtime",
                                         "--out", str(work / "realtime"))),
        "paper": (work / "paper", ("paper", "--out", str(work / "paper"))),
    }
    for name, (folder, command) in jobs.items():
        if args.reuse and complete(folder):
            continue
        times[name] = msds(*command)
    sizes = {}
    for model in ("nmcm", "linear"):
        for figure in RUN_FIGURES:
            target = GALLERY / "run" / model / figure
            sizes[target] = store(work / "run" / model / figure, target)
    target = GALLERY / "run" / "realtime_latency.png"
    sizes[target] = store(work / "realtime" / "nmcm" / "realtime_latency.png", target)
    for figure in PAPER_FIGURES:
        target = GALLERY / "paper" / figure
        sizes[target] = store(work / "paper" / figure, target)
    for target, size in sizes.items():
        print(f"{size / 1024:6.0f} kB  {target.relative_to(ROOT)}")
    print(f"{len(sizes)} figures, {sum(sizes.values()) / 1024:.0f} kB in all; runs in {work}")
    for name, seconds in times.items():
        print(f"msds {name}: {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
