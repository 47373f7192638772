"""A whole model data file as one record: rotor, the (identical) AMBs, the PID, the speeds.

A model file has the sections ``[operation]``, ``[rotor]`` (with sub-tables),
``[amb]`` and ``[controller]`` (:mod:`fmus.model_data.records` for the rules). The
reference model ships as ``fmus/model_data/reference_msds.toml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from amb_nmcm.linear_law import linear_coefficients
from amb_nmcm.parameters import AMBParameters
from controller.parameters import PIDParameters
from fmus.model_data.amb_section import amb_from_table
from fmus.model_data.records import DEFAULT_MODEL_FILE, build_record, model_tables
from fmus.model_data.rotor_section import operation_from_table, rotor_from_table
from rotor_fe.assembly import RotorSystem, assemble
from rotor_fe.parameters import OperatingPoint, RotorModel

if TYPE_CHECKING:  # python-control is not needed to read a model (the FMUs read them)
    from controller.closed_loop import ConventionalMSDS

__all__ = ["MSDSModel", "load_model"]


@dataclass(frozen=True)
class MSDSModel:
    """The whole model: rotor, the (identical) AMBs, the PID and the operating point."""

    rotor: RotorModel
    amb: AMBParameters
    controller: PIDParameters
    operation: OperatingPoint
    source: str = "<memory>"

    def conventional_loop(self, system: RotorSystem | None = None) -> ConventionalMSDS:
        """The conventional MSDS of this model: Eq. 4 gains of ``amb``, its PID and r_s.

        ``system`` is the assembled rotor if the caller has it already.
        """
        from controller.closed_loop import ConventionalMSDS

        k_i, k_s = linear_coefficients(self.amb)
        return ConventionalMSDS(
            system=assemble(self.rotor) if system is None else system,
            amb_nodes=tuple(self.rotor.amb_nodes),
            pid=self.controller,
            current_stiffness_n_a=k_i,
            displacement_stiffness_n_m=k_s,
            speed_ratio=self.operation.speed_ratio,
        )


def load_model(path: str | Path | None = None) -> MSDSModel:
    """Load a model data file; ``None`` loads the shipped reference model.

    Parameters
    ----------
    path : str or Path, optional
        TOML model file.

    Returns
    -------
    MSDSModel

    Raises
    ------
    ModelFileError
        One line naming the file and the field.
    """
    tables, name = model_tables(path)
    return MSDSModel(
        rotor=rotor_from_table(tables["rotor"], f"{name}: rotor"),
        amb=amb_from_table(tables["amb"], f"{name}: amb"),
        controller=build_record(PIDParameters, tables["controller"], f"{name}: controller"),
        operation=operation_from_table(tables["operation"], f"{name}: operation"),
        source=str(Path(path) if path is not None else DEFAULT_MODEL_FILE),
    )
