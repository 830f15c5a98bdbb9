"""The report's whole-car section (cosim.report.full_car) on the built FMUs: its figures are written,
its table holds the physical invariants of the symmetric car, and its sentences are the table's numbers."""

from __future__ import annotations

import re

from conftest import SSP


def test_the_whole_car_section_states_what_its_table_shows(built, tmp_path):
    from cosim.report.full_car import BODY_FIGURE, TIRE_FIGURE, full_car_section

    lines = full_car_section(SSP, tmp_path)
    assert (tmp_path / BODY_FIGURE).stat().st_size > 0 and (tmp_path / TIRE_FIGURE).stat().st_size > 0
    rows = {}
    for line in lines:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 8 and cells[0] in ("bump", "hump"):
            rows[(cells[0], cells[1])] = [float(c) for c in cells[2:]]
    assert len(rows) == 6
    # the hump is the same on both tracks and the car is left-right symmetric: no roll, shown as 0
    # (it printed 3.84e-14, the rounding), and drawn as 0 in the figure
    for (road, configuration), values in rows.items():
        if road == "hump":
            assert values[2] == 0.0, configuration  # peak roll [mrad]
    hump_roll = [line for line in lines if line.startswith("| hump |")]
    assert all(line.split("|")[5].strip() == "0" for line in hump_roll), hump_roll
    # the sentence's percentages, recomputed from the table's (rounded) peaks within their rounding
    sentence = next(line for line in lines if line.startswith("- **Over the hump**"))
    passive, active = rows[("hump", "full-car-passive")], rows[("hump", "full-car-thesis-ch4-optimised")]
    stated = float(re.search(r"thesis-ch4-optimised (\d+) % less peak pitch", sentence)[1])
    assert abs(stated - 100 * (1 - active[1] / passive[1])) <= 1.0
    modes = [line for line in lines if line.startswith("| full-car-passive |")]
    assert [m.split("|")[2].strip() for m in modes[:3]] == ["heave", "pitch", "roll"]


def test_the_hump_roll_panel_draws_zero(built):
    """The roll of the symmetric car over the hump is rounding noise (1e-14 of the bump's): the body
    figure draws it as 0, not as noise scaled up to fill its panel."""
    from cosim import load_system, simulate
    from cosim.report.full_car import SCENARIOS, SHOWN, STEP, STOP, plot_body

    with load_system(SSP) as system:
        results = {(s.name, c): simulate(system, c, s.road, stop_time=STOP, step_size=STEP)
                   for s in SCENARIOS for c in SHOWN}
    figure = plot_body(results)
    column = [s.name for s in SCENARIOS].index("hump")
    roll = figure.axes[2 * len(SCENARIOS) + column]  # row 3 (roll), the hump's column
    assert all(max(abs(line.get_ydata())) == 0.0 for line in roll.get_lines()), roll.get_title()
    bump = figure.axes[2 * len(SCENARIOS) + [s.name for s in SCENARIOS].index("bump")]
    assert all(max(abs(line.get_ydata())) > 1.0 for line in bump.get_lines())  # the bump's roll: mrad
