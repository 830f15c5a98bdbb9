"""The SSP in a third-party engine: libcosim loads it with its own SSP loader and runs every
configuration; the master's plain Jacobi mode gives the same numbers."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SSP, configuration_plan

from cosim import simulate
from cosim.runtime.libcosim import run_libcosim

CONFIGURATIONS = ["passive", "thesis-ch4-initial", "thesis-ch4-stage1", "thesis-ch4-optimised", "thesis-ch4-stage3",
                  "thesis-ch4-stage4", "thesis-ch4-optimised-hydraulic", "thesis-ch4-optimised-scaled", "thesis-ch5-asymmetric",
                  "thesis-ch5-cancellation-dip", "thesis-ch5-cancellation-bump", "thesis-ch5-cancellation",
                  "skyhook-comfort", "skyhook-hybrid", "skyhook-semi-active", "lqr-comfort", "lqr-balanced",
                  "lqr-handling", "hinf-balanced",
                  # the whole car: ten FMUs, four instances each of one actuator FMU and of one controller FMU
                  "full-car-passive", "full-car-thesis-ch4-optimised", "full-car-skyhook-comfort", "full-car-hydraulic",
                  "full-car-lqr-balanced",
                  # and with one central VehicleController: seven FMUs
                  "full-car-lqr", "full-car-modal-skyhook"]


def test_every_shipped_configuration_is_tested(system):
    assert sorted(system.configurations) == sorted(CONFIGURATIONS)


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
def test_libcosim_equals_the_jacobi_mode(system, configuration):
    """Every Real output at every step within 1e-9 of its largest magnitude (same step, 0.5 s)."""
    theirs = run_libcosim(SSP, configuration, stop_time=0.5, step_size=1e-3)
    ours = simulate(system, configuration, stop_time=0.5, step_size=1e-3, coupling="jacobi")
    assert sorted(theirs.columns) == sorted(ours.columns)
    assert theirs["time"] == pytest.approx(ours["time"][1:], abs=1e-12)
    for column in ours.columns[1:]:
        scale = max(np.max(np.abs(ours[column])), 1e-12)
        difference = np.max(np.abs(theirs[column] - ours[column][1:])) / scale
        assert difference < 1e-9, (column, difference)


def test_jacobi_differs_from_gauss_seidel_by_the_coupling_error(system):
    """A check that the two modes are not the same code path: Jacobi holds the actuator force one
    step longer, so with feedback the body acceleration differs, by less than its coupling error.
    On a well-damped loop (thesis-ch4-optimised-scaled, wheel-hop damping 0.11): the lightly damped
    shipped design turns Jacobi's delay into a difference larger than the response itself."""
    jacobi = simulate(system, "thesis-ch4-optimised-scaled", stop_time=0.5, step_size=1e-3, coupling="jacobi")
    seidel = simulate(system, "thesis-ch4-optimised-scaled", stop_time=0.5, step_size=1e-3)
    difference = np.max(np.abs(jacobi["plant.body.a"] - seidel["plant.body.a"])) / np.max(np.abs(seidel["plant.body.a"]))
    assert 1e-4 < difference < 0.5


FULL_CAR = [c for c in CONFIGURATIONS if c.startswith("full-car-")]


@pytest.mark.parametrize("configuration", FULL_CAR)
def test_ecos_runs_the_whole_car_as_the_jacobi_mode(system, ecos, tmp_path, monkeypatch, configuration):
    """ecos on a full-car variant SSD (as SystemStructure.ssd of a copy of the SSP: ecos opens an
    SSP's default SSD), 0.5 s at 1 ms, every output within 1e-9 of its largest magnitude: those
    without direct feed-through against the master's Jacobi mode; all of them against plain
    Jacobi in fmpy with the outputs read as ecos reads them, once the new inputs are set (so
    that an output with feed-through, a body acceleration, sees the new actuator forces)."""
    from cosim.analysis.importers import variant_ssp
    from hosts.fmpy_script import jacobi

    monkeypatch.chdir(tmp_path)  # where the script unpacks the FMUs
    plan = configuration_plan(system, configuration)
    ecos_order = jacobi({**plan, "stop": 0.5, "step": 1e-3, "read_after_exchange": True})
    variant = system.for_configuration(configuration)
    held = {f"{name}.{o.variable.name}" for name, component in variant.components.items()
            for o in component.model_description.outputs if not o.dependencies}
    ours = simulate(system, configuration, stop_time=0.5, step_size=1e-3, coupling="jacobi")
    watched = plan["columns"]
    rows = []
    with ecos.EcosSimulation(step_size=1e-3, ssp_path=str(variant_ssp(SSP, configuration, tmp_path))) as simulation:
        simulation.init(parameter_set=configuration)  # the .ssv files' ParameterSet name
        for k in range(501):
            if k:
                simulation.step()
            rows.append([simulation.get_real(name.replace(".", "::", 1)) for name in watched])
    rows = np.array(rows)
    assert len(held) > 40 and len(watched) > len(held) + 10
    for column, name in enumerate(watched):
        scale = max(np.max(np.abs(ours[name])), 1e-12)
        assert np.max(np.abs(rows[:, column] - ecos_order[:, column + 1])) / scale < 1e-9, name
        if name in held:
            assert np.max(np.abs(rows[:, column] - ours[name])) / scale < 1e-9, name
