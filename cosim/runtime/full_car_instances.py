"""The whole car's instance names: its configurations (cosim.export.full_car) run the road as
``road``, the FullCar as ``plant``, at each corner c an actuator ``actuator_c``, and either a
controller ``controller_c`` at each corner or one central VehicleController ``controller``; the
analyses and metrics of the whole car find them by these names."""

from __future__ import annotations

ROAD, PLANT, CENTRAL = "road", "plant", "controller"
CENTRAL_MODEL = "VehicleController"  # the controller that sees the whole car


def is_full_car(models) -> bool:
    """Whether a configuration's plant (``System.models``: instance -> model) is the whole car."""
    return models.get(PLANT) == "FullCar"


def corner_instances(corner: str) -> tuple[str, str]:
    """The corner's actuator and controller instance names."""
    return f"actuator_{corner}", f"controller_{corner}"


def is_central(models) -> bool:
    """Whether a whole car's configuration (``System.models``) runs one central controller."""
    return models.get(CENTRAL) == CENTRAL_MODEL


def full_car_names(system) -> list[str]:
    """The configurations of a loaded system whose plant is the whole car, in its order."""
    return [name for name in system.configurations if is_full_car(system.for_configuration(name).models())]
