"""``suspension optimise``: the thesis ch. IV parameter optimisation, stage by stage."""

from __future__ import annotations

import math
from pathlib import Path

from cosim.analysis.defaults import HORIZON, READINGS, SHIPPED_READING, VERIFY_STEP
from cosim.cli.common import command, ssp_option, write_option, written_folder


def add_parser(commands) -> None:
    parser = command(commands, "optimise", "the thesis ch. IV parameter optimisation, stage by stage")
    ssp_option(parser)
    parser.add_argument("--base", default="thesis-ch4-initial", metavar="NAME",
                        help="configuration giving the car and the actuator gain (default: %(default)s)")
    parser.add_argument("--reading", choices=READINGS, default=SHIPPED_READING,
                        help="reading of eq. 4.43 to follow (SPEC 5.7): 'constant' reads its 3200 as 2400000, "
                             "'scaled' multiplies the printed model by 750 (default: %(default)s, the one "
                             "thesis-ch4-optimised ships; the other's stages are written with its name appended)")
    parser.add_argument("--own-stage1", action="store_true",
                        help="build stages 2-4 on this search's own (tau, C1) instead of the thesis's "
                             "tau = 0.0012 s, C1 = 84 lb s/ft")
    parser.add_argument("--horizon", type=float, default=HORIZON,
                        help="cost horizon in s after the road step (default: %(default)s)")
    parser.add_argument("--step-size", type=float, default=VERIFY_STEP,
                        help="communication step of the co-simulated check in s (default: %(default)s)")
    parser.add_argument("--no-verify", action="store_true", help="skip co-simulating the optimum")
    write_option(parser, "each stage as a configuration folder")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    optimise(Path(arguments.ssp), arguments.base, arguments.own_stage1, arguments.horizon,
             None if arguments.no_verify else arguments.step_size, written_folder(arguments.write), arguments.reading)
    return 0


def optimise(ssp: Path, base: str, own_stage_one: bool, horizon: float, step_size: float | None,
             write_to: Path | None, reading: str = SHIPPED_READING) -> None:
    """Search every stage, verify by co-simulation, print, write configurations."""
    from cosim.analysis.linear import LinearModel
    from cosim.analysis.optimise import (FEEDBACK, THESIS_STAGE_ONE, cosimulated_tracking, format_stage_table,
                                         optimise_stages, reference_state_space, si_overrides, stage_configuration,
                                         stage_description, tracking_cost)
    from cosim.paths import configurations_folder
    from cosim.runtime import load_system
    from cosim.runtime.configurations import write_configuration

    with load_system(ssp) as system:
        start = LinearModel.of(system, base)
        results = optimise_stages(start, own_stage_one=own_stage_one, horizon=horizon, reading=reading,
                                  progress=print)
        thesis_stage_one = start.with_thesis_values(**THESIS_STAGE_ONE, **{name: 0.0 for name in FEEDBACK})
        cosimulated = []
        for result in results:
            if step_size is None:
                cosimulated.append(math.nan)
                continue
            print(f"stage {result.stage.number}: co-simulating the FMUs at {step_size * 1000:g} ms")
            cosimulated.append(cosimulated_tracking(system, base, si_overrides(result.model), horizon, step_size,
                                                    reading=reading).cost)
    print(f"\ncost J = integral of (x2 - x2_ref)^2 dt over {horizon:g} s for a unit road step, eq. 4.43 read "
          f"'{reading}'; gains in thesis units (lb s/ft, lb s2/ft, lb/ft)\n")
    print(format_stage_table(results, cosimulated, tracking_cost(thesis_stage_one, reference_state_space(reading),
                                                                 horizon)))
    if write_to is not None:
        source = configurations_folder() / base
        for result in results:
            target = write_configuration(source, write_to / stage_configuration(result.stage, reading),
                                         stage_description(result, horizon, reading), si_overrides(result.model))
            print(f"wrote {target}")
