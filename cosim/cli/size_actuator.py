"""``suspension size-actuator``: size the hydraulic actuator (thesis ch. III) to a linear one."""

from __future__ import annotations

from actuator.hydraulic_sizing import THESIS_CH4, Choices
from cosim.cli.common import command, write_option, written_folder


def add_parser(commands) -> None:
    parser = command(commands, "size-actuator",
                     "size the hydraulic actuator (thesis ch. III) to a linear one (tau, C1, G), eqs. 4.5-4.7")
    chosen = Choices()
    for option, default, text in (
            ("--time-constant", THESIS_CH4["time_constant"], "tau in s"),
            ("--damping", THESIS_CH4["damping"], "C1 in N s/m (84 lb s/ft)"),
            ("--gain", THESIS_CH4["gain"], "G in N/A (360 lb/mA)"),
            ("--ram-area", chosen.ram_area, "ram area A in m2 (1 in2)"),
            ("--supply-pressure", chosen.supply_pressure, "absolute supply pressure in Pa"),
            ("--return-pressure", chosen.return_pressure, "absolute return pressure in Pa"),
            ("--solenoid-gain", chosen.solenoid_gain, "k0 in m/A, within 0.00508-0.0203 (0.0002-0.0008 in/mA)"),
            ("--spool-travel", chosen.spool_travel, "spool travel limit in m (0.015 in)"),
            ("--leakage", chosen.leakage, "leakage across the piston in m3/(s Pa)"),
            ("--bulk-modulus", chosen.bulk_modulus, "fluid bulk modulus in Pa"),
            ("--density", chosen.density, "fluid density in kg/m3")):
        parser.add_argument(option, type=float, default=default, help=f"{text} (default: %(default).6g)")
    write_option(parser, "the configuration thesis-ch4-optimised-hydraulic")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from actuator.hydraulic_sizing import size
    from cosim.analysis.actuator_sizing import format_sizing, write_hydraulic_configuration

    targets = {"time_constant": arguments.time_constant, "damping": arguments.damping, "gain": arguments.gain}
    choices = Choices(ram_area=arguments.ram_area, supply_pressure=arguments.supply_pressure,
                      return_pressure=arguments.return_pressure, solenoid_gain=arguments.solenoid_gain,
                      spool_travel=arguments.spool_travel, leakage=arguments.leakage,
                      bulk_modulus=arguments.bulk_modulus, density=arguments.density)
    sizing = size(targets["time_constant"], targets["damping"], targets["gain"], choices)
    print(format_sizing(sizing, targets))
    write_to = written_folder(arguments.write)
    if write_to is not None:
        print(f"wrote {write_hydraulic_configuration(sizing, write_to)}")
    return 0
