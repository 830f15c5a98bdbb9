"""The FMI cross-check files written by the build: valid, and reproduced by fmpy.simulate_fmu."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
from fmpy.util import read_csv, read_ref_opt_file

from conftest import FMUS, MODELS

from cosim import __version__
from cosim.export.cross_check import SYSTEM_OUTPUTS, folder


@pytest.mark.parametrize("model", [*MODELS, *SYSTEM_OUTPUTS])
def test_cross_check_files_are_valid_and_reproduced(built, model):
    """Each component FMU's and each system FMU's (whose reference is the master's run of its
    default configuration, in-process), reproduced by fmpy.simulate_fmu to 1e-9 of each peak."""
    directory = folder(FMUS / "cross-check", model, __version__)
    assert validate_test_fmu(str(directory)) == []
    options = read_ref_opt_file(str(directory / f"{model}_ref.opt"))
    reference = read_csv(str(directory / f"{model}_ref.csv"))
    inputs = directory / f"{model}_in.csv"
    result = simulate_fmu(str(directory / f"{model}.fmu"), fmi_type="CoSimulation",
                          start_time=options["StartTime"], stop_time=options["StopTime"],
                          step_size=options["StepSize"], output_interval=options["StepSize"],
                          input=read_csv(str(inputs)) if inputs.is_file() else None,
                          output=list(reference.dtype.names[1:]))
    assert len(result) == len(reference)
    assert result["time"] == pytest.approx(reference["time"], abs=1e-12)
    for name in reference.dtype.names[1:]:
        scale = max(np.max(np.abs(reference[name])), 1e-12)
        assert np.max(np.abs(result[name] - reference[name])) / scale < 1e-9, name
    # every reference exercises its model: the defaults are the thesis's car, gains and road step
    assert any(np.ptp(reference[name]) > 0 for name in reference.dtype.names[1:])
