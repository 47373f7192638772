"""Build small scenarios for the tests: in memory, or as edited copies of a scenario file."""

from pathlib import Path

from fmus.model_data.records import DEFAULT_MODEL_FILE
from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE, parse_scenario


def scenario_file_from(folder, changes=(), base=DEFAULT_SCENARIO_FILE, name="case.toml",
                       model=DEFAULT_MODEL_FILE, extra=""):
    """A copy of the scenario file ``base`` as ``folder/name``: each ``(old, new)`` of
    ``changes`` replaced (``old`` must occur), the model named by its absolute path
    (``model``; the copy is not beside the model files), ``extra`` TOML appended."""
    text = Path(base).read_text()
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    path = Path(folder) / name
    path.write_text(text.replace('model = ""', f'model = "{model}"') + extra)
    return path


def scenario_from(amb_models=("linear",), step_s=2.5e-5, stop_time_s=0.05, coupling="gauss-seidel",
                  system="", load=None, controller=None, simulation=None, units=None,
                  operation=None, injection=None, source=Path("test_scenario.toml"), model=""):
    """A scenario at 200 rad/s, r_s 1.2, no load unless given, stepped at the reference
    controller board's sample time (2.5e-5 s); extra tables override."""
    sim = {"step_s": step_s, "stop_time_s": stop_time_s, "coupling": coupling,
           "output_interval_s": step_s}
    sim.update(simulation or {})
    data = {
        "scenario": {"name": "test", "amb_models": list(amb_models), "system": system,
                     "model": str(model)},
        "operation": {"omega_inner_rad_s": 200.0, "speed_ratio": 1.2, **(operation or {})},
        "load": {"force_n": 0.0, **(load or {})},
        "simulation": sim,
    }
    if controller:
        data["controller"] = controller
    if units:
        data["units"] = units
    if injection:
        data["injection"] = injection
    return parse_scenario(data, Path(source).resolve())
