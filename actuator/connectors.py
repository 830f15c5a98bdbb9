"""The connectors every actuator shares (SPEC section 3): the valve current and the stroke
velocity in, with their input derivatives, and the force out, with its derivatives.

An actuator is a force between body and axle; a new one keeps these names, so that an SSP
variant swaps it for another without touching the connections. What only one actuator reports
(the hydraulic one's pressure and flows) it declares beside them (:func:`outputs_with`).
"""

from __future__ import annotations

from fmu_runtime.declarations import INPUT, OUTPUT, Variable, with_derivatives

INPUTS = with_derivatives((
    Variable("current", INPUT, "A", "Valve solenoid current (i)"),
    Variable("stroke.velocity", INPUT, "m/s", "Ram stroke velocity Y' = x2' - x1'"),
))
FORCE = Variable("force", OUTPUT, "N", "Actuator force (F), positive pushes the body up and the wheel down")
FORCE_DERIVATIVES = (
    Variable("der(force)", OUTPUT, "N/s", "Force rate F' for the current inputs, 0 while the force rests on a limit",
             depends_on=("current", "stroke.velocity")),
    Variable("der(der(force))", OUTPUT, "N/s2", "Second derivative of the force, 0 while it rests on a limit",
             depends_on=("current", "stroke.velocity", "der(current)", "der(stroke.velocity)")),
)
OUTPUTS = (FORCE, *FORCE_DERIVATIVES)


def outputs_with(extra: tuple[Variable, ...]) -> tuple[Variable, ...]:
    """The shared outputs with an actuator's own ``extra`` ones after the force."""
    return (FORCE, *extra, *FORCE_DERIVATIVES)
