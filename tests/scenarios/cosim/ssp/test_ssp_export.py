"""The SSP export of a scenario: the package, its SSD, the bindings and the signal FMU.

* the SSD is valid against the SSP 1.0 schema shipped with fmpy, each inline
  parameter set against the SSV schema, and fmpy's reader reads it;
* one component per unit plus ``operation``, the FMUs packed byte for byte, one
  connection per (output, input) pair of the system description, connectors typed as
  in the FMUs' model descriptions, by the FMUs' own names (PIDBoard);
* the bindings are exactly what ``open_units`` sets (recorded from the handles);
* ``OperationSignals.fmu`` with the exported parameters gives the master's operation
  signals bit for bit, whatever round-off the host's time carries;
* what cannot be exported is one line.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree
from numpy.testing import assert_array_equal

from scenarios.cosim.fmi.fmu_handle import FMUHandle
from scenarios.cosim.handles.unit_handle import NativeHandle
from scenarios.cosim.ssp.engine_runs import read_ssp_info
from scenarios.cosim.ssp.package import NS, SSD_FILE
from scenarios.runs.run import prepare
from scenarios.runs.scenario_file import load_scenario
from scenarios.runs.ssp_export import SIGNALS_COMPONENT, SSPExportError, export_ssp
from scenarios.runs.units_setup import close_all, open_units, operation_signals, unit_fmus
from tests.scenarios.scenario_builders import scenario_from

ROOT = Path(__file__).resolve().parents[4]
FIG9 = ROOT / "scenarios" / "fig9_unloaded.toml"
PID_BOARD = ROOT / "scenarios" / "fig10_pid_board.toml"
SCHEMA_DIR = Path(__import__("fmpy.ssp", fromlist=["ssp"]).__file__).parent / "schema"


def _ssd(path: Path) -> etree._Element:
    with zipfile.ZipFile(path) as archive:
        return etree.fromstring(archive.read(SSD_FILE))


#: A force-coupled MSDS (units exchange values only), so that PIDBoard, which offers no
#: interface laws, can replace the controller whatever the shipped system connects.
FORCE_COUPLED = "\n".join(
    ['[units.rotor]\nfmu = "DualRotor"\nrole = "rotor"',
     '[units.controller]\nfmu = "Controller"\nrole = "controller"']
    + [f'[units.amb{k}]\nfmu = "AMB"\nrole = "amb"' for k in (1, 2, 3)]
    + [f'[[connections]]\nfrom = "operation.{s}"\nto = ["rotor.{s}"]'
       for s in ("omega_inner", "omega_outer", "load_force")]
    + [f'[[connections]]\nfrom = "rotor.{a}_amb{k}"\nto = ["controller.{a}_amb{k}", "amb{k}.{a}"]'
       f'\n[[connections]]\nfrom = "controller.i_{a}_amb{k}"\nto = ["amb{k}.i_{a}"]'
       f'\n[[connections]]\nfrom = "amb{k}.f{a}"\nto = ["rotor.f{a}_amb{k}"]'
       for k in (1, 2, 3) for a in "xy"]) + "\n"


def _pid_board_scenario(fmu_dir: Path, folder: Path):
    """fig10_pid_board's controller (mapping from the shipped file) on the force-coupled
    system, with the PIDBoard of ``fmu_dir``."""
    import tomllib

    system = folder / "force_coupled_msds.toml"
    system.write_text(FORCE_COUPLED)
    table = dict(tomllib.loads(PID_BOARD.read_text())["units"]["controller"])
    table["fmu"] = str(fmu_dir / Path(table["fmu"]).name)
    return scenario_from(amb_models=["nmcm", "linear"], system=str(system),
                         load={"force_n": 200.0}, units={"controller": table},
                         source=folder / "pid_board_case.toml")


@pytest.fixture(scope="module")
def fig9_ssp(ssp_fmu_dir, tmp_path_factory):
    return export_ssp(load_scenario(FIG9), tmp_path_factory.mktemp("ssp") / "fig9.ssp",
                      fmu_dir=ssp_fmu_dir)


@pytest.fixture(scope="module")
def pid_board_ssp(ssp_fmu_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("pid_board")
    scenario = _pid_board_scenario(ssp_fmu_dir, folder)
    return scenario, export_ssp(scenario, folder / "pid_board.ssp", "linear",
                                fmu_dir=ssp_fmu_dir)


def test_ssd_is_valid_ssp_1_0_and_fmpy_reads_it(fig9_ssp):
    from fmpy.ssp.ssd import read_ssd

    root = _ssd(fig9_ssp)
    schema = etree.XMLSchema(file=str(SCHEMA_DIR / "SystemStructureDescription.xsd"))
    assert schema.validate(root), schema.error_log
    ssv = etree.XMLSchema(file=str(SCHEMA_DIR / "SystemStructureParameterValues.xsd"))
    sets = root.findall(".//ssd:ParameterValues/ssv:ParameterSet", NS)
    assert len(sets) == len(root.findall(".//ssd:Component", NS))
    for parameter_set in sets:
        assert ssv.validate(etree.ElementTree(parameter_set)), ssv.error_log
    ssd = read_ssd(str(fig9_ssp), validate=True)  # fmpy validates again
    assert [c.name for c in ssd.system.elements] == [
        *load_scenario(FIG9).simulation.order, SIGNALS_COMPONENT]


def test_the_package_holds_each_fmu_once_byte_for_byte(fig9_ssp, ssp_fmu_dir):
    root = _ssd(fig9_ssp)
    sources = {c.get("name"): c.get("source") for c in root.iterfind(".//ssd:Component", NS)}
    assert sources["amb1"] == sources["amb2"] == sources["amb3"] == "resources/AMB.fmu"
    assert sources[SIGNALS_COMPONENT] == "resources/OperationSignals.fmu"
    with zipfile.ZipFile(fig9_ssp) as archive:
        assert sorted(archive.namelist()) == sorted({SSD_FILE, *sources.values()})
        for resource in set(sources.values()):
            built = ssp_fmu_dir / Path(resource).name
            assert archive.read(resource) == built.read_bytes()


def test_connections_and_connectors_follow_the_system_description(pid_board_ssp, ssp_fmu_dir):
    """Every (output, input) pair once, by the FMUs' own names; connectors typed as in the
    model descriptions: connected inputs, every Real output, the parameters set."""
    scenario, path = pid_board_ssp
    _, system = prepare(scenario)
    root = _ssd(path)

    def fmu_name(unit: str, variable: str) -> str:
        return variable if unit == SIGNALS_COMPONENT else system.units[unit].fmu_name(variable)

    expected = sorted((c.source[0], fmu_name(*c.source), u, fmu_name(u, v))
                      for c in system.connections for u, v in c.targets)
    found = sorted((c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                    c.get("endConnector")) for c in root.iterfind(".//ssd:Connection", NS))
    assert found == expected
    assert ("rotor", "x_amb1", "controller", "meas_1") in found
    assert ("controller", "cmd_2", "amb1", "i_y") in found

    files = unit_fmus(system, scenario, ssp_fmu_dir)
    from fmpy import read_model_description

    files[SIGNALS_COMPONENT] = (None, read_model_description(
        str(ssp_fmu_dir / "OperationSignals.fmu")))
    for comp in root.iterfind(".//ssd:Component", NS):
        name = comp.get("name")
        md_vars = {v.name: v for v in files[name][1].modelVariables}
        connected = {e for _, _, u, e in expected if u == name}
        bound = {p.get("name") for p in comp.iterfind(".//ssv:Parameter", NS)}
        connectors = {}
        for c in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            v = md_vars[c.get("name")]
            assert c.get("kind") == v.causality
            assert etree.QName(c[0]).localname == v.type
            connectors[c.get("name")] = c.get("kind")
        assert {n for n, k in connectors.items() if k == "input"} == connected
        assert {n for n, k in connectors.items() if k == "output"} == {
            v.name for v in md_vars.values() if v.causality == "output" and v.type == "Real"}
        assert {n for n, k in connectors.items() if k == "parameter"} == bound
    controller = root.find(".//ssd:Component[@name='controller']", NS)
    assert controller.get("source") == "resources/PIDBoard.fmu"
    info = read_ssp_info(path)
    assert info.channel("controller", "cmd_1") == "controller.i_x_amb1"
    assert info.channel("controller", "meas_6") == "controller.y_amb3"


def _recorded_parameters(monkeypatch, scenario, amb_model, fmu_dir):
    """What open_units sets on each unit, recorded from the handles, in order."""
    recorded: dict[str, dict] = {}
    for cls in (NativeHandle, FMUHandle):
        original = cls.set_parameters

        def spy(self, values, _original=original):
            recorded.setdefault(self.name, {}).update(values)
            _original(self, values)

        monkeypatch.setattr(cls, "set_parameters", spy)
    model, system = prepare(scenario)
    close_all(open_units(system, scenario, model, amb_model, "native", fmu_dir))
    return recorded


@pytest.mark.parametrize("case", ["fig9", "pid_board"])
def test_bindings_are_exactly_what_the_master_sets(case, fig9_ssp, pid_board_ssp, ssp_fmu_dir,
                                                   monkeypatch):
    scenario, path, amb_model = ((load_scenario(FIG9), fig9_ssp, "nmcm") if case == "fig9"
                                 else (*pid_board_ssp, "linear"))
    recorded = _recorded_parameters(monkeypatch, scenario, amb_model, ssp_fmu_dir)
    bound = read_ssp_info(path).parameters
    assert set(bound) == {*recorded, SIGNALS_COMPONENT}
    for unit, values in recorded.items():
        assert list(bound[unit]) == list(values), unit
        for name, value in values.items():
            kind, written = bound[unit][name]
            converted = {"Real": float, "Integer": int, "Boolean": bool, "String": str}[kind]
            assert type(written) is converted and written == converted(value), (unit, name)
            if kind == "Real":  # bit for bit
                assert np.float64(written).view(np.int64) == np.float64(value).view(np.int64)
    amb = bound["amb1"]["model"] if "amb1" in bound else None
    assert amb == ("String", amb_model)


def test_experiment_step_and_recommended_order(fig9_ssp):
    scenario = load_scenario(FIG9)
    root = _ssd(fig9_ssp)
    experiment = root.find("ssd:DefaultExperiment", NS)
    assert float(experiment.get("startTime")) == 0.0
    assert float(experiment.get("stopTime")) == scenario.simulation.stop_time_s
    step = experiment.find(".//osp:FixedStepAlgorithm", NS)
    assert float(step.get("baseStepSize")) == scenario.simulation.step_s
    master = root.find("ssd:Annotations/ssc:Annotation/msds:Master", NS)
    assert master.get("order").split() == [*scenario.simulation.order, SIGNALS_COMPONENT]
    assert master.get("coupling") == scenario.simulation.coupling
    assert float(master.get("stepSize")) == scenario.simulation.step_s
    info = read_ssp_info(fig9_ssp)
    assert info.n_steps == scenario.simulation.n_steps


def _signals_fmu(path: Path, parameters: dict):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier="OperationSignals", instanceName="operation")
    fmu.instantiate()
    for name, (kind, value) in parameters.items():
        {"Real": fmu.setReal, "Boolean": fmu.setBoolean}[kind]([vr[name]], [value])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, [vr[s] for s in ("omega_inner", "omega_outer", "load_force")]


@pytest.mark.parametrize("clock", ["master", "accumulated", "nanoseconds"])
def test_operation_signals_fmu_gives_the_masters_values_bit_for_bit(clock, ssp_fmu_dir,
                                                                    tmp_path):
    """Run-up and load ramp; after doStep(t_k, h) the outputs are the master's signals at
    t_k+1 = (k + 1) h, after initialisation those at 0, whether the host's t_k is k h,
    a running sum of h (fmpy.ssp) or k * 100000 ns / 1e9 (libcosim)."""
    h, n = 1e-4, 600
    scenario = scenario_from(
        operation={"run_up_to_rad_s": 420.0, "run_up_start_s": 0.011, "run_up_time_s": 0.031},
        load={"force_n": 173.0, "start_time_s": 0.004, "ramp_time_s": 0.023}, stop_time_s=0.06)
    path = export_ssp(scenario, tmp_path / "signals.ssp", fmu_dir=ssp_fmu_dir)
    model, _ = prepare(scenario)
    fmu, outputs = _signals_fmu(ssp_fmu_dir / "OperationSignals.fmu",
                                read_ssp_info(path).parameters[SIGNALS_COMPONENT])
    signals = operation_signals(scenario, model)
    expected, got = np.zeros((n + 1, 3)), np.zeros((n + 1, 3))
    got[0] = fmu.getReal(outputs)
    signals(0.0, expected[0])
    t = 0.0
    for k in range(n):
        t = {"master": k * h, "accumulated": t, "nanoseconds": k * 100_000 / 1e9}[clock]
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        got[k + 1] = fmu.getReal(outputs)
        signals(0.0 + (k + 1) * h, expected[k + 1])
        t += h
    fmu.terminate()
    fmu.freeInstance()
    assert_array_equal(got.view(np.int64), expected.view(np.int64))
    assert expected[:, 0].min() == 200.0 and expected[:, 0].max() == 420.0
    assert 0.0 < expected[60, 2] < 173.0 and expected[-1, 2] == 173.0


def test_fmpy_validates_the_signal_fmu(ssp_fmu_dir):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(ssp_fmu_dir / "OperationSignals.fmu")) == []


def test_a_missing_replacement_fmu_is_one_line(tmp_path):
    scenario = scenario_from(units={"controller": {"fmu": "vendor/board.fmu",
                                                   "role": "controller"}},
                             source=tmp_path / "case.toml")
    with pytest.raises(SSPExportError, match=r"^case\.toml: units\.controller\.fmu: FMU file "
                                             r"not found: .*vendor/board\.fmu$"):
        export_ssp(scenario, tmp_path / "out.ssp")
    assert not (tmp_path / "out.ssp").exists()


def test_a_folder_as_output_is_one_line(tmp_path):
    with pytest.raises(SSPExportError, match=r"^--out .* is a folder; give the \.ssp file"):
        export_ssp(scenario_from(), tmp_path)


def test_a_connection_to_a_variable_the_fmu_lacks_is_one_line(ssp_fmu_dir, tmp_path):
    scenario = scenario_from(units={"amb2": {"fmu": "AMB", "role": "amb",
                                             "variables": {"x": "x_journal"}}})
    with pytest.raises(SSPExportError, match=r"connection to amb2\.x: the FMU of unit 'amb2' "
                                             r"has no Real input 'x_journal'; its inputs are: "):
        export_ssp(scenario, tmp_path / "out.ssp", fmu_dir=ssp_fmu_dir)


def test_a_unit_named_operation_cannot_be_exported(tmp_path):
    scenario = scenario_from(units={"operation": {"fmu": "AMB", "role": "amb"}},
                             simulation={"order": ["rotor", "controller", "amb1", "amb2", "amb3",
                                                   "operation"]})
    with pytest.raises(SSPExportError, match=r"units\.operation: the name is taken by the "
                                             r"operation signals"):
        export_ssp(scenario, tmp_path / "out.ssp")
