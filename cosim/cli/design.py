"""``suspension design {lqr,hinf,skyhook,full-lqr,modal-skyhook}``: feedback laws beyond the thesis, written
as configurations (the last two: the whole car's central VehicleController)."""

from __future__ import annotations

import argparse
from pathlib import Path

from cosim.analysis.defaults import (DESIGN_BASE, DESIGN_WEIGHTS, FULL_CAR_DESIGN_BASE, FULL_CAR_WEIGHTS, HINF_MARGIN,
                                     MODAL_SKYHOOK_DESIGN, ROAD_CLASS, ROAD_SEED, ROAD_SPEED, SKYHOOK_DESIGN)
from cosim.cli.common import command, ssp_option, write_option, written_folder
from cosim.paths import CENTRAL_FOLDER

WEIGHTS = (("--comfort", "comfort", "on body acceleration x2'' [s4/m2]"),
           ("--tire-load", "tire_load", "on the dynamic tire load K1 (x0 - x1) [1/N2]"),
           ("--travel", "travel", "on suspension travel x2 - x1 [1/m2]"),
           ("--force", "force", "on the actuator force F [1/N2], > 0"))
FULL_CAR_WEIGHT_OPTIONS = (("--heave", "heave", "on the heave acceleration z'' [s4/m2]"),
                           ("--pitch", "pitch", "on the pitch acceleration [s4/rad2]"),
                           ("--roll", "roll", "on the roll acceleration [s4/rad2]"),
                           ("--tire-load", "tire_load", "on each wheel's dynamic tire load [1/N2]"),
                           ("--travel", "travel", "on each corner's travel [1/m2]"),
                           ("--force", "force", "on each actuator force [1/N2], > 0"))


def add_parser(commands) -> None:
    parser = command(commands, "design", "design a feedback law beyond the thesis (LQR, H-infinity state feedback, "
                                         "skyhook) and write it as a configuration")
    laws = parser.add_subparsers(dest="law", required=True, metavar="LAW")
    lqr = laws.add_parser("lqr", help="LQR state feedback (python-control lqr) for the StateFeedbackController",
                          description="LQR state feedback u = -K x on x = [x1 - x0, x1', x2 - x1, x2'], minimising "
                                      "the integral of the weighted squares of comfort, tire load, travel and force "
                                      "(SI weights; see cosim.analysis.design).")
    hinf = laws.add_parser("hinf", help="H-infinity full-information state feedback (python-control, slycot)",
                           description="H-infinity state feedback: the least gamma from road velocity to the "
                                       "weighted outputs (bisection on the game Riccati equation), the gain at "
                                       "--margin times it; its norm checked by python-control's linfnorm (slycot).")
    hinf.add_argument("--margin", type=float, default=HINF_MARGIN,
                      help="gamma over its least value (default: %(default)s)")
    sky = laws.add_parser("skyhook", help="skyhook / groundhook / hybrid damping for the SkyhookController",
                          description="F = -alpha c_sky x2' + (1 - alpha) c_ground x1', active or semi-active, "
                                      "turned into current through the actuator.")
    sky.add_argument("--sky", type=float, default=SKYHOOK_DESIGN["sky"], help="c_sky in N s/m (default: %(default)s)")
    sky.add_argument("--ground", type=float, default=SKYHOOK_DESIGN["ground"],
                     help="c_ground in N s/m (default: %(default)s)")
    sky.add_argument("--blend", type=float, default=SKYHOOK_DESIGN["blend"],
                     help="alpha, 1 skyhook to 0 groundhook (default: %(default)s)")
    sky.add_argument("--mode", choices=("active", "semi-active"), default=SKYHOOK_DESIGN["mode"],
                     help="default: %(default)s")
    sky.add_argument("--replaced", type=float, default=SKYHOOK_DESIGN["replaced"],
                     help="part of the shock absorber B the law cancels, 0 to 1, besides the actuator's C1 "
                          "(default: %(default)s)")
    for law, sub in (("lqr", lqr), ("hinf", hinf), ("skyhook", sky)):
        ssp_option(sub)
        sub.add_argument("--base", default=DESIGN_BASE, metavar="NAME",
                         help="configuration giving the car and the actuator (default: %(default)s)")
        if law != "skyhook":
            for option, dest, text in WEIGHTS:
                sub.add_argument(option, dest=dest, type=float, default=DESIGN_WEIGHTS[dest],
                                 help=f"weight {text} (default: %(default).4g)")
        sub.add_argument("--road-class", default=ROAD_CLASS, metavar="A-H",
                         help="ISO 8608 class of the road the report of the design and the configuration use "
                              "(default: %(default)s)")
        sub.add_argument("--speed", type=float, default=ROAD_SPEED, help="vehicle speed in m/s (default: %(default)s)")
        sub.add_argument("--seed", type=int, default=ROAD_SEED, help="seed of the random road (default: %(default)s)")
        sub.add_argument("--name", default=f"{law}-custom", help="configuration name (default: %(default)s)")
        write_option(sub, "the design as a configuration (and its controller in ssp/components.toml)")
        sub.set_defaults(handler=run)
    full = laws.add_parser("full-lqr", help="the whole car's LQR (python-control lqr) for the central "
                                            "VehicleController",
                           description="LQR state feedback u = -K x of the four actuator forces on the whole car's "
                                       "state x = [travels (4), tire forces' total, pitch and roll moments, heave, "
                                       "pitch and roll velocities, wheel velocities (4)], the road velocities its "
                                       "white-noise disturbance (SI weights; see cosim.analysis.full_car_design).")
    for option, dest, text in FULL_CAR_WEIGHT_OPTIONS:
        full.add_argument(option, dest=dest, type=float, default={**DESIGN_WEIGHTS, **FULL_CAR_WEIGHTS}[dest],
                          help=f"weight {text} (default: %(default).4g)")
    modal = laws.add_parser("modal-skyhook", help="modal skyhook on heave, pitch and roll with groundhook per wheel "
                                                  "for the central VehicleController",
                            description="Sky dampers on the body's heave, pitch and roll velocities, their forces "
                                        "distributed to the four actuators (the input decoupling transformation), "
                                        "a groundhook on each wheel, blended by alpha.")
    modal.add_argument("--sky", type=float, default=MODAL_SKYHOOK_DESIGN["sky"],
                       help="the sky damper [N s/m] at each corner that sets the modal ones: heave 4 c, pitch c sum "
                            "x^2, roll c sum y^2 (default: %(default)s)")
    for mode in ("heave", "pitch", "roll"):
        modal.add_argument(f"--{mode}-damping", type=float, help=f"the {mode} sky damper itself "
                           f"[{'N s/m' if mode == 'heave' else 'N m s/rad'}], instead of --sky's")
    modal.add_argument("--ground", type=float, default=MODAL_SKYHOOK_DESIGN["ground"],
                       help="c_ground in N s/m (default: %(default)s)")
    modal.add_argument("--blend", type=float, default=MODAL_SKYHOOK_DESIGN["blend"],
                       help="alpha, 1 sky dampers to 0 groundhook (default: %(default)s)")
    modal.add_argument("--replaced", type=float, default=MODAL_SKYHOOK_DESIGN["replaced"],
                       help="part of the shock absorber B the law cancels, 0 to 1, besides the actuator's C1 "
                            "(default: %(default)s)")
    corner = laws.add_parser("corner-lqr", help="the quarter car's LQR designed for each corner's station of the "
                                                "whole car, a StateFeedbackController at each corner",
                             description="The quarter car's LQR (as 'design lqr') on each corner's wheel station of "
                                         "the whole car: its share of the body at rest, its axle's wheel, spring, "
                                         "damper and tire; written as one set per corner.")
    for option, dest, text in WEIGHTS:
        corner.add_argument(option, dest=dest, type=float, default=DESIGN_WEIGHTS[dest],
                            help=f"weight {text} (default: %(default).4g)")
    for law, sub in (("full-lqr", full), ("modal-skyhook", modal), ("corner-lqr", corner)):
        ssp_option(sub)
        sub.add_argument("--base", default=FULL_CAR_DESIGN_BASE, metavar="NAME",
                         help="full-car configuration giving the car and the corners' actuator (default: %(default)s)")
        sub.add_argument("--name", default=f"full-car-{law}-custom", help="configuration name (default: %(default)s)")
        sub.add_argument("--write", nargs="?", const="", metavar="DIR",
                         help=f"write the law as DIR/NAME/controller.ssv (corner-lqr: controller_<corner>.ssv) "
                              f"(default when given without DIR: "
                              f"ssp/{CENTRAL_FOLDER} of the project folder), the full-car configuration NAME; then "
                              "run 'suspension build'")
        sub.set_defaults(handler=run_central)


def run(arguments: argparse.Namespace) -> int:
    from cosim.analysis import design
    from cosim.analysis.linear import LinearModel
    from cosim.analysis.random_road import RandomRoad
    from cosim.paths import configurations_folder
    from cosim.runtime import load_system, parameter_values

    road = RandomRoad(arguments.road_class, arguments.speed, arguments.seed)
    with load_system(Path(arguments.ssp)) as system:
        values = parameter_values(system, arguments.base)
        models = system.for_configuration(arguments.base).models()
    model = design.design_model(values, models)
    if arguments.law == "skyhook":
        controller = design.skyhook_values(arguments.sky, arguments.ground, arguments.blend, arguments.mode,
                                           model.parameters, arguments.replaced)
        summary = (f"{arguments.mode} hybrid skyhook c_sky = {arguments.sky:g} N s/m, c_ground = "
                   f"{arguments.ground:g} N s/m, alpha = {arguments.blend:g}, cancelling C1 and "
                   f"{arguments.replaced:g} of B")
    else:
        weights = design.Weights(*(getattr(arguments, dest) for _, dest, _ in WEIGHTS))
        listed = ", ".join(f"{dest} {getattr(weights, dest):.4g}" for _, dest, _ in WEIGHTS)
        if arguments.law == "lqr":
            gains = design.lqr_gains(model, weights)
            summary = f"LQR, weights (SI) {listed}"
        else:
            found = design.hinf_gains(model, weights, arguments.margin)
            gains = found.gains
            summary = (f"H-infinity state feedback, weights (SI) {listed}: gamma = {found.gamma:.4g} "
                       f"({arguments.margin:g} x the least, {found.gamma_min:.4g}), closed-loop norm "
                       f"{found.norm:.4g} (slycot AB13DD)")
        print("force gains K [N per unit of x1 - x0, x1', x2 - x1, x2']: "
              + ", ".join(f"{k:.6g}" for k in gains))
        controller = design.state_feedback_values(model, gains)
    controller_model = design.CONTROLLER_MODELS[arguments.law]
    print(summary)
    for name, (value, unit) in controller.items():
        print(f"  controller.{name} = {value!r} {unit}".rstrip())
    closed = {key: value for key, value in values.items() if not key.startswith("controller.")}
    closed.update(design.controller_overrides(controller))
    if arguments.law != "skyhook" or arguments.mode == "active":  # semi-active skyhook is not linear
        print(design.describe_design(LinearModel.from_values(closed, {**models, "controller": controller_model}),
                                     road))
    write_to = written_folder(arguments.write)
    if write_to is not None:
        description = (f"Beyond the thesis: {summary}; the car and actuator of {arguments.base}; road: "
                       f"{road.label()}, written by 'suspension design {arguments.law}'")
        target = design.write_design(write_to, arguments.name, configurations_folder() / arguments.base,
                                     design.CONTROLLER_MODELS[arguments.law], controller, road, description)
        print(f"wrote {target} (controller {design.CONTROLLER_MODELS[arguments.law]}, recorded in "
              f"{write_to.parent / 'components.toml'}); then run 'suspension build'")
    return 0


def run_central(arguments: argparse.Namespace) -> int:
    import numpy as np

    from cosim.analysis import full_car_design as design
    from cosim.analysis.full_car_linear import FullCarLinearModel
    from cosim.paths import central_designs_folder
    from cosim.runtime import load_system

    with load_system(Path(arguments.ssp)) as system:
        car, actuator = design.design_inputs(system, arguments.base)
    _, damping, gain = actuator
    if arguments.law == "corner-lqr":
        return _corner_lqr(arguments, car, actuator)
    if arguments.law == "full-lqr":
        weights = design.FullCarWeights(*(getattr(arguments, dest) for _, dest, _ in FULL_CAR_WEIGHT_OPTIONS))
        gains = design.full_lqr_gains(design.FullCarDesignModel.of(car), weights)
        listed = ", ".join(f"{dest} {getattr(weights, dest):.4g}" for _, dest, _ in FULL_CAR_WEIGHT_OPTIONS)
        summary = f"the whole car's LQR, weights (SI) {listed}"
        values = design.vehicle_controller_values(car, gain, damping, "state-feedback", gains)
    else:
        modal = design.modal_dampings(car, arguments.sky)
        for mode in ("heave", "pitch", "roll"):
            if getattr(arguments, f"{mode}_damping") is not None:
                modal[f"{mode}_damping"] = getattr(arguments, f"{mode}_damping")
        if not 0.0 <= arguments.replaced <= 1.0:
            raise SystemExit(f"--replaced {arguments.replaced!r}: expected the part of B cancelled, in [0, 1]")
        damper = car.front_damper_damping
        values = design.vehicle_controller_values(car, gain, damping + arguments.replaced * damper, "modal-skyhook",
                                                  ground_damping=arguments.ground, blend=arguments.blend, **modal)
        summary = (f"the whole car's modal skyhook c_heave = {modal['heave_damping']:.5g} N s/m, c_pitch = "
                   f"{modal['pitch_damping']:.5g} N m s/rad, c_roll = {modal['roll_damping']:.5g} N m s/rad, "
                   f"c_ground = {arguments.ground:g} N s/m, alpha = {arguments.blend:g}, cancelling C1 and "
                   f"{arguments.replaced:g} of B")
    print(summary)
    for name, (value, unit) in values.items():
        if value or not name.startswith("state_gain."):
            print(f"  controller.{name} = {value!r} {unit}".rstrip())
    law = design.central_law({name: value for name, (value, _) in values.items()})
    poles = FullCarLinearModel.central(car, [actuator] * 4, law.sensor_gains()).poles()
    slowest = min(poles, key=lambda pole: -pole.real)
    print(f"closed loop (the linear car, the corners' actuators with their lag): 18 poles, the slowest "
          f"{slowest.real:.3f}{abs(slowest.imag):+.3f}j /s; {'stable' if np.max(poles.real) < 0 else 'UNSTABLE'}")
    if arguments.write is not None:
        folder = Path(arguments.write) if arguments.write else central_designs_folder()
        description = (f"Beyond the thesis: {summary}; the car and actuators of {arguments.base}, written by "
                       f"'suspension design {arguments.law}'")
        print(f"wrote {design.write_central_design(folder, arguments.name, values, description)}; then run "
              "'suspension build'")
    return 0


def _corner_lqr(arguments: argparse.Namespace, car, actuator) -> int:
    from cosim.analysis import full_car_design as design
    from cosim.analysis.design import Weights
    from controller.state_feedback_controller import StateFeedbackController, StateFeedbackParameters
    from controller.vehicle_controller import corner_blocks
    from cosim.analysis.full_car_linear import FullCarLinearModel
    from cosim.paths import central_designs_folder
    from fmu_runtime.declarations import from_fmi_values

    weights = Weights(*(getattr(arguments, dest) for _, dest, _ in WEIGHTS))
    sets = design.corner_lqr_values(car, actuator, weights)
    listed = ", ".join(f"{dest} {getattr(weights, dest):.4g}" for _, dest, _ in WEIGHTS)
    summary = f"the quarter car's LQR designed for each corner's station, weights (SI) {listed}"
    print(summary)
    for corner, values in sets.items():
        gains = ", ".join(f"{values[n][0]:.6g}" for n in values if n.startswith("state_gain."))
        print(f"  {corner}: body share {values['model.body.mass'][0]:.1f} kg, K [A per unit] {gains}")
    laws = [StateFeedbackController(from_fmi_values(StateFeedbackParameters, {k: v for k, (v, _) in values.items()}))
            .sensor_gains() for values in sets.values()]
    poles = FullCarLinearModel.central(car, [actuator] * 4, corner_blocks(laws)).poles()
    print(f"closed loop (the linear car): the slowest pole {max(poles.real):.3f} /s; "
          f"{'stable' if max(poles.real) < 0 else 'UNSTABLE'}")
    if arguments.write is not None:
        folder = Path(arguments.write) if arguments.write else central_designs_folder()
        description = (f"Beyond the thesis: {summary}; the car and actuators of {arguments.base}, written by "
                       "'suspension design corner-lqr'")
        for path in design.write_corner_designs(folder, arguments.name, sets, description):
            print(f"wrote {path}")
        print("then run 'suspension build'")
    return 0
