"""The whole car's instance names: its configurations (cosim.export.full_car) run the road as
``road``, the FullCar as ``plant`` and at each corner c an actuator ``actuator_c`` and a controller
``controller_c``; the analyses and metrics of the whole car find them by these names."""

from __future__ import annotations

ROAD, PLANT = "road", "plant"


def is_full_car(models) -> bool:
    """Whether a configuration's plant (``System.models``: instance -> model) is the whole car."""
    return models.get(PLANT) == "FullCar"


def corner_instances(corner: str) -> tuple[str, str]:
    """The corner's actuator and controller instance names."""
    return f"actuator_{corner}", f"controller_{corner}"
