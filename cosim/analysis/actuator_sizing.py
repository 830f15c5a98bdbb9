"""``suspension size-actuator``: the physical actuator of a linear one, and what it asks of hardware.

The sizing itself is :func:`actuator.hydraulic_sizing.size`. This module compares the
result with reference figures of hardware a car could carry and writes the
configuration that runs it in the SSP's hydraulic variant.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

from actuator.hydraulic_sizing import Sizing
from cosim.paths import configurations_folder
from cosim.runtime.configurations import write_configuration, write_parameter_set
from fmu_runtime.declarations import INCH, LBF, LBF_PER_FT, LBF_PER_MA, parameter_set

HYDRAULIC_CONFIGURATION = "thesis-ch4-optimised-hydraulic"
LITRE_PER_MINUTE = 1e-3 / 60.0  # m3/s


@dataclass(frozen=True)
class Hardware:
    """Reference figures of common hardware (assumed typical values, not limits of physics)."""

    pressure_rating: float = 21e6  # Pa: 3000 psi, the usual rating of mobile hydraulic valves and hoses
    pump_flow: float = 8 * LITRE_PER_MINUTE  # m3/s: a car's power-steering pump
    pump_power: float = 3e3  # W: about what an engine-driven accessory pump may draw
    port_width: float = 0.0314  # m: every edge fully ported round a 10 mm spool (pi d)


def assess(sizing: Sizing, hardware: Hardware = Hardware()) -> list[tuple[str, str, str, bool]]:
    """(quantity, value, what common hardware offers, within it?) for each requirement."""
    p = sizing.parameters
    drop = p.supply_pressure - p.return_pressure
    rows = [
        ("supply pressure above return", f"{drop / 1e6:.3g} MPa ({drop / 6894.757:.0f} psi)",
         f"<= {hardware.pressure_rating / 1e6:.3g} MPa rating", drop <= hardware.pressure_rating),
        ("quiescent supply flow (open centre)", f"{sizing.quiescent_flow / LITRE_PER_MINUTE:.4g} l/min",
         f"<= {hardware.pump_flow / LITRE_PER_MINUTE:.3g} l/min pump", sizing.quiescent_flow <= hardware.pump_flow),
        ("peak supply flow (full spool travel)", f"{sizing.peak_flow / LITRE_PER_MINUTE:.4g} l/min",
         f"<= {hardware.pump_flow / LITRE_PER_MINUTE:.3g} l/min pump", sizing.peak_flow <= hardware.pump_flow),
        ("quiescent hydraulic power", f"{sizing.quiescent_power / 1e3:.4g} kW",
         f"<= {hardware.pump_power / 1e3:.3g} kW", sizing.quiescent_power <= hardware.pump_power),
        ("peak hydraulic power", f"{sizing.peak_power / 1e3:.4g} kW", f"<= {hardware.pump_power / 1e3:.3g} kW",
         sizing.peak_power <= hardware.pump_power),
        ("metering port width per edge", f"{p.port_width * 1000:.4g} mm",
         f"<= {hardware.port_width * 1000:.3g} mm (10 mm spool)", p.port_width <= hardware.port_width),
    ]
    return rows


def format_sizing(sizing: Sizing, targets: dict[str, float], hardware: Hardware = Hardware()) -> str:
    """The sizing table (SI and thesis units), the linearised check and the hardware assessment."""
    p = sizing.parameters
    linear = p.linearised()
    lines = ["linear actuator to size:",
             f"  tau = {targets['time_constant'] * 1000:.4g} ms, C1 = {targets['damping']:.6g} N s/m "
             f"({targets['damping'] / LBF_PER_FT:.4g} lb s/ft), G = {targets['gain']:.6g} N/A "
             f"({targets['gain'] / LBF_PER_MA:.4g} lb/mA)",
             "physical parameters (actuator.*):"]
    thesis = {"m2": (1 / INCH ** 2, "in2"), "m3": (1 / INCH ** 3, "in3"), "m": (1 / INCH, "in"),
              "m/A": (1 / (INCH * 1000), "in/mA"), "Pa": (1 / 6894.757, "psi")}
    for field in fields(p):
        declaration = field.metadata["fmi"]
        value = getattr(p, field.name)
        factor, unit = thesis.get(declaration.unit, (None, ""))
        extra = f"  ({value * factor:.5g} {unit})" if factor else ""
        lines.append(f"  {declaration.name:28s} = {value:.6g} {declaration.unit}{extra}")
    lines += [
        "linearised at the centre (eqs. 4.5-4.7): "
        f"tau = {linear['time_constant'] * 1000:.4g} ms, C1 = {linear['damping']:.6g} N s/m, G = {linear['gain']:.6g} N/A",
        f"  flow gain Cx = {linear['flow_gain']:.4g} m2/s, pressure coefficient Cp = "
        f"{linear['pressure_coefficient']:.4g} m3/(s Pa)",
        f"rated current (full spool travel) {sizing.rated_current * 1000:.4g} mA; force limit A (Ps - Pr) = "
        f"{sizing.force_limit:.5g} N ({sizing.force_limit / LBF:.4g} lb), reached by G i at "
        f"{sizing.saturation_current * 1000:.4g} mA",
        f"no-load ram speed at full travel {sizing.peak_ram_speed:.4g} m/s; each chamber holds a fluid column of "
        f"{sizing.chamber_length:.4g} m (V / A)",
        "",
        f"{'requirement':38s} {'needs':>22s}   common hardware              ok",
    ]
    for quantity, value, offer, fits in assess(sizing, hardware):
        lines.append(f"{quantity:38s} {value:>22s}   {offer:28s} {'yes' if fits else 'NO'}")
    lines.append(f"\nAn open-centre valve of damping C1 spends about 2 F_limit^2 / C1 = "
                 f"{2 * sizing.force_limit ** 2 / targets['damping'] / 1e3:.4g} kW at the centre whatever the sizing "
                 "choices (with no leakage): the thesis's small C1 makes the actuator power-hungry.")
    return "\n".join(lines)


def write_hydraulic_configuration(sizing: Sizing, parameters_root: Path, base: str = "thesis-ch4-optimised") -> Path:
    """``<root>/thesis-ch4-optimised-hydraulic/``: the road, plant and controller of the repository's
    configuration ``base``, and the sized actuator."""
    target = parameters_root / HYDRAULIC_CONFIGURATION
    linear = sizing.parameters.linearised()
    description = (f"Thesis ch. IV optimised gains ({base}) with the physical hydraulic actuator of ch. III, sized "
                   f"by 'suspension size-actuator' to tau = {linear['time_constant'] * 1000:.4g} ms, C1 = "
                   f"{linear['damping'] / LBF_PER_FT:.4g} lb s/ft, G = {linear['gain'] / LBF_PER_MA:.4g} lb/mA; "
                   "road: +4 in step at 0.1 s")

    write_configuration(configurations_folder() / base, target, description, {})
    write_parameter_set(target / "actuator.ssv", HYDRAULIC_CONFIGURATION, description,
                        parameter_set(sizing.parameters))
    return target
