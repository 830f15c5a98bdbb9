"""``suspension describe``: the thesis's "system description program" for a configuration."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from cosim.analysis.full_car_linear import FullCarLinearModel, format_modes
from cosim.analysis.linear import LinearModel
from cosim.runtime.parameters import parameter_values
from cosim.runtime.system import load_system
from cosim.runtime.full_car_instances import is_full_car
from fmu_runtime.vehicle import GEOMETRY_SOURCE


def describe_configuration(ssp: Path, configuration: str | None, as_json: bool = False) -> str:
    """The description of ``configuration`` as text (or JSON), or the list of configurations."""
    with load_system(ssp) as system:
        if configuration is None:
            if as_json:
                return json.dumps(system.configurations, indent=2)
            width = max(map(len, system.configurations), default=0)
            return "\n".join(f"{name:{width}s}  {text}" for name, text in system.configurations.items())
        values = parameter_values(system, configuration)
        if is_full_car(system.for_configuration(configuration).models()):
            description = describe_full_car(FullCarLinearModel.of(system, configuration), configuration, values)
            return json.dumps(description, indent=2) if as_json else format_full_car(description)
        model = LinearModel.of(system, configuration)
    description = describe_model(model, configuration, values)
    return json.dumps(description, indent=2) if as_json else format_description(description)


def describe_model(model: LinearModel, configuration: str, values: dict[str, Any]) -> dict[str, Any]:
    """Everything ``describe`` reports, as JSON-ready data (complex numbers as [re, im])."""
    description = model.description()
    peak_db, peak_omega = model.peaks()["body"]
    notes = []
    if any(values.get(f"actuator.{name}", 0.0) not in (0.0, values.get("actuator.gain"))
           for name in ("gain_positive", "gain_negative")):
        notes.append("asymmetric actuator gains are nonlinear: the linear loop uses actuator.gain")
    if values.get("plant.tire.liftoff"):
        notes.append("tire lift-off is nonlinear: the linear loop is the car with the tire in contact")
    if values.get("actuator.force_max", 1e9) < 1e9 or values.get("actuator.force_min", -1e9) > -1e9:
        notes.append("force limits are nonlinear: the linear loop is the unsaturated actuator")
    return {
        "configuration": configuration,
        "transfer_function": "X2/X0 = numerator / characteristic polynomial (eq. 4.21; coefficients of s^n ... s^0)",
        **{key: value for key, value in description.items() if key not in ("poles", "zeros")},
        "poles": [[p.real, p.imag] for p in description["poles"]],
        "zeros": [[z.real, z.imag] for z in description["zeros"]],
        "low_frequency_mode": model.low_frequency_mode(),
        "peak_body_gain_db": peak_db,
        "peak_body_gain_frequency": peak_omega,
        "thesis_values": model.thesis_values(),
        "parameters": {name: value for name, value in sorted(values.items())},
        "notes": notes,
    }


def describe_full_car(model: FullCarLinearModel, configuration: str, values: dict[str, Any]) -> dict[str, Any]:
    """What ``describe`` reports of a full-car configuration: the closed loop's modes and poles."""
    notes = []
    if any(v for k, v in values.items() if k.endswith(".tire.liftoff")):
        notes.append("tire lift-off is nonlinear: the linear loop is the car with its tires in contact")
    notes.append("each corner's actuator and law enter as the quarter car's linear loop takes them "
                 "(a HydraulicActuator through its centre linearisation)")
    car = model.car
    return {
        "configuration": configuration,
        "states": 2 * 7 + 4,
        "modes": model.modes(),
        "slowest_decay_rate": float(-np.max(model.poles().real)),
        "geometry": {"wheelbase": car.wheelbase, "dynamic_index": car.pitch_inertia / (
            car.body_mass * car.front_distance * car.rear_distance), "source": GEOMETRY_SOURCE},
        "parameters": {name: value for name, value in sorted(values.items())},
        "notes": notes,
    }


def format_full_car(d: dict[str, Any]) -> str:
    """The human-readable form of :func:`describe_full_car`'s data."""
    geometry = d["geometry"]
    lines = [f"configuration {d['configuration']}: the whole car's linear loop, {d['states']} states "
             "(heave, pitch, roll, four wheels, their rates, four actuator forces)",
             *format_modes(d["modes"]),
             f"slowest decay rate: {d['slowest_decay_rate']:.4g} 1/s",
             f"wheelbase {geometry['wheelbase']:.4g} m, dynamic index I_y / (m a b) = {geometry['dynamic_index']:.3f}; "
             f"geometry and inertias: {geometry['source']}",
             "parameters (SI; those the configuration binds):"]
    width = max(map(len, d["parameters"]), default=0)
    lines += [f"  {name:{width}s} = {value!r}" for name, value in d["parameters"].items()]
    lines += [f"note: {note}" for note in d["notes"]]
    return "\n".join(lines)


def format_description(d: dict[str, Any]) -> str:
    """The human-readable form of :func:`describe_model`'s data."""
    lines = [f"configuration {d['configuration']}: road-to-body transfer function X2/X0, order {d['order']}"]
    lines.append("characteristic polynomial (s^n ... s^0):")
    lines.append("  SI [kg^2 s^k]:       " + "  ".join(f"{c:.8g}" for c in d["characteristic_polynomial_si"]))
    lines.append("  thesis [slug^2 s^k]: " + "  ".join(f"{c:.8g}" for c in d["characteristic_polynomial_thesis"]))
    lines.append("numerator:")
    lines.append("  SI:                  " + "  ".join(f"{c:.8g}" for c in d["numerator_si"]))
    lines.append("  thesis:              " + "  ".join(f"{c:.8g}" for c in d["numerator_thesis"]))
    lines.append("poles [1/s]:   natural frequency [rad/s]   damping ratio")
    for mode in d["modes"]:
        lines.append(f"  {_complex(mode['real'], mode['imag']):>24s}   {mode['natural_frequency']:10.4g}   "
                     f"{mode['damping_ratio']:10.4g}")
    lines.append("zeros [1/s]:")
    lines += [f"  {_complex(real, imag):>24s}" for real, imag in d["zeros"]] or ["  none"]
    mode = d["low_frequency_mode"]
    lines.append(f"low-frequency (body) mode: {mode['natural_frequency']:.4g} rad/s, damping ratio "
                 f"{mode['damping_ratio']:.4g}")
    lines.append(f"static gain X2/X0 = {d['static_gain']:.6g}, X1/X0 = {d['wheel_static_gain']:.6g}")
    lines.append(f"peak |X2/X0| = {d['peak_body_gain_db']:.3f} dB at {d['peak_body_gain_frequency']:.4g} rad/s")
    lines.append("thesis units: " + ", ".join(f"{k} = {v:.6g}" for k, v in d["thesis_values"].items()))
    lines.append("parameters (SI):")
    width = max(map(len, d["parameters"]), default=0)
    lines += [f"  {name:{width}s} = {value!r}" for name, value in d["parameters"].items()]
    lines += [f"note: {note}" for note in d["notes"]]
    return "\n".join(lines)


def _complex(real: float, imag: float) -> str:
    return f"{real:.4f}" if imag == 0 else f"{real:.4f} {'+' if imag > 0 else '-'} {abs(imag):.4f}j"
