"""The whole car's configurations: SSDs of its FMU instances and their parameter sets, written by the build.

A full-car configuration runs the TwoTrackRoad (``road``), the FullCar (``plant``) and at each
corner c of ``fl``, ``fr``, ``rl``, ``rr`` an actuator ``actuator_c``, four instances of one
actuator FMU, each with its own parameter set. Its controllers are either

* corner controllers ``controller_c``, four instances of one controller FMU, connected to the
  car's corner exactly as the quarter car's actuator and controller are connected to the
  QuarterCar (SystemStructure.ssd): ten instances; or
* one central VehicleController ``controller``, which takes the sensors of all four corners
  (``fl.wheel.z`` ... under the corners' prefixes) and gives the four currents (``fl.current`` ...):
  seven instances.

The corners' parameter sets are those of a quarter-car configuration (:data:`FULL_CAR_CONFIGURATIONS`),
so that each corner runs that configuration's actuator (and law); a central controller's set is
``ssp/full-car/<configuration>/controller.ssv``, as ``suspension design full-lqr`` and ``design
modal-skyhook`` write it, and a law designed per corner ``controller_<corner>.ssv`` (``design
corner-lqr``): every folder there is a configuration (:func:`full_car_configurations`).
The car and the road take their FMUs' defaults; the road's wheelbase and track are the car's in effect
(cosim.runtime.parameters), so its parameter sets leave them out. The SSDs keep to the
subset fmpy, libcosim and ecos read alike: SSP 1.0, one flat system, component-level bindings to
``.ssv`` files under ``resources/``.
"""

from __future__ import annotations

from pathlib import Path

from lxml import etree

from cosim.export.components import component_of, slave_class
from cosim.paths import CENTRAL_FOLDER
from cosim.runtime.configurations import write_parameter_set
from cosim.runtime.parameters import ROAD_GEOMETRY
from controller.sensors import SENSORS
from cosim.runtime.full_car_instances import CENTRAL, CENTRAL_MODEL, PLANT, ROAD, corner_instances
from fmu_runtime.declarations import BASE_UNITS, parameter_set
from plant.full_car import CORNERS, FullCarParameters
from plant.two_track_road import TwoTrackRoadParameters

# full-car configuration: (the quarter-car configuration whose actuator and controller sets each
# corner takes, actuator model, controller model)
FULL_CAR_CONFIGURATIONS = {
    "full-car-passive": ("passive", "LinearActuator", "FeedbackController"),
    "full-car-thesis-ch4-optimised": ("thesis-ch4-optimised", "LinearActuator", "FeedbackController"),
    "full-car-skyhook-comfort": ("skyhook-comfort", "LinearActuator", "SkyhookController"),
    "full-car-hydraulic": ("thesis-ch4-optimised-hydraulic", "HydraulicActuator", "FeedbackController"),
}
# the corners' actuator in a configuration of ssp/full-car/, and the corner controller of one with a set per corner
DESIGN_ACTUATORS = ("thesis-ch4-optimised", "LinearActuator")
PER_CORNER_MODEL = "StateFeedbackController"
_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
_SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"


def full_car_configurations(source: Path) -> dict[str, tuple[str, str, str]]:
    """Every full-car configuration of the SSP sources ``source``: (the quarter-car configuration whose
    actuator (and controller) sets the corners take, actuator model, controller model). Besides
    :data:`FULL_CAR_CONFIGURATIONS`, each folder of ``source/full-car``: with a ``controller.ssv``, a
    central VehicleController's configuration; with ``controller_<corner>.ssv`` for every corner, one
    of a StateFeedbackController designed for each corner's station (``suspension design corner-lqr``)."""
    folders = sorted(folder for folder in (source / CENTRAL_FOLDER).glob("*") if folder.is_dir())
    found = {}
    for folder in folders:
        if (folder / f"{CENTRAL}.ssv").is_file():
            found[folder.name] = (*DESIGN_ACTUATORS, CENTRAL_MODEL)
        elif all((folder / f"{corner_instances(c)[1]}.ssv").is_file() for c in CORNERS):
            found[folder.name] = (*DESIGN_ACTUATORS, PER_CORNER_MODEL)
    return {**FULL_CAR_CONFIGURATIONS, **found}


def connections(corner: str, central: bool = False) -> list[tuple[str, str, str, str]]:
    """(from instance, connector, to instance, connector) of one corner: the quarter car's ten, to the
    corner's controller or (``central``) to the central one under the corner's prefix."""
    actuator, controller = corner_instances(corner)
    controller, prefix = (CENTRAL, f"{corner}.") if central else (controller, "")
    return [(ROAD, f"{corner}.z", PLANT, f"{corner}.road.z"),
            (actuator, "force", PLANT, f"{corner}.actuator.force"),
            *((PLANT, f"{corner}.{sensor}", controller, prefix + sensor) for sensor in SENSORS),
            (controller, f"{prefix}current", actuator, "current"),
            (PLANT, f"{corner}.suspension.velocity", actuator, "stroke.velocity")]


def _connectors(model: str) -> list[tuple[str, str, str]]:
    """(name, kind, unit) of every input and output the model's FMU declares."""
    wrapper = slave_class(component_of(model))
    return [(v.name, kind, v.unit) for kind, declared in (("input", wrapper.inputs), ("output", wrapper.outputs))
            for v in declared if not v.internal]


def full_car_ssd(configuration: str, actuator: str, controller: str) -> str:
    """The SSD of a full-car configuration, as text."""
    root = etree.Element(f"{{{_SSD}}}SystemStructureDescription", nsmap={"ssc": _SSC, "ssd": _SSD},
                         version="1.0", name="FullCar",
                         description="The whole car: a two-track road, the full car, and an actuator and a controller "
                                     "at each of its four corners; SI units")
    system = etree.SubElement(root, f"{{{_SSD}}}System", name="FullCar",
                              description="Four wheel stations of the quarter car's exchangeable parts on one body")
    elements = etree.SubElement(system, f"{{{_SSD}}}Elements")
    central = controller == CENTRAL_MODEL
    instances = [(ROAD, "TwoTrackRoad"), (PLANT, "FullCar")]
    for corner in CORNERS:
        actuator_instance, controller_instance = corner_instances(corner)
        instances += [(actuator_instance, actuator)] + ([] if central else [(controller_instance, controller)])
    if central:
        instances.append((CENTRAL, controller))
    units = set()
    for name, model in instances:
        component = etree.SubElement(elements, f"{{{_SSD}}}Component", name=name,
                                     type="application/x-fmu-sharedlibrary", source=f"resources/{model}.fmu")
        connectors = etree.SubElement(component, f"{{{_SSD}}}Connectors")
        for connector, kind, unit in _connectors(model):
            element = etree.SubElement(connectors, f"{{{_SSD}}}Connector", name=connector, kind=kind)
            etree.SubElement(element, f"{{{_SSC}}}Real", unit=unit)
            units.add(unit)
        bindings = etree.SubElement(component, f"{{{_SSD}}}ParameterBindings")
        etree.SubElement(bindings, f"{{{_SSD}}}ParameterBinding",
                         source=f"resources/parameters/{configuration}/{name}.ssv")
    joined = etree.SubElement(system, f"{{{_SSD}}}Connections")
    for corner in CORNERS:
        for start, start_connector, end, end_connector in connections(corner, central):
            etree.SubElement(joined, f"{{{_SSD}}}Connection", startElement=start, startConnector=start_connector,
                             endElement=end, endConnector=end_connector)
    declared = etree.SubElement(root, f"{{{_SSD}}}Units")
    for unit in sorted(units):
        element = etree.SubElement(declared, f"{{{_SSC}}}Unit", name=unit)
        etree.SubElement(element, f"{{{_SSC}}}BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
    etree.SubElement(root, f"{{{_SSD}}}DefaultExperiment", startTime="0.0", stopTime="3.0")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + etree.tostring(root, encoding="unicode", pretty_print=True)


def full_car_parameter_sets(source: Path, staging: Path) -> dict[str, list[Path]]:
    """Write every full-car configuration's parameter sets into ``staging/<configuration>/`` from
    the quarter-car configurations under ``source/parameters``; {configuration: its .ssv files}."""
    written = {}
    car = FullCarParameters()
    # the road's wheelbase and track are the car's in effect (cosim.runtime.parameters): not written here
    road = {name: value for name, value in parameter_set(TwoTrackRoadParameters()).items()
            if name not in ROAD_GEOMETRY}
    for configuration, (quarter, _, controller) in full_car_configurations(source).items():
        folder = staging / configuration
        folder.mkdir(parents=True, exist_ok=True)
        central = controller == CENTRAL_MODEL
        own = source / CENTRAL_FOLDER / configuration  # the whole car's own controller sets, if any
        per_corner = controller == PER_CORNER_MODEL and configuration not in FULL_CAR_CONFIGURATIONS  # its own sets
        description = (f"The whole car with {quarter}'s actuator at each corner and a central {controller}" if central
                       else f"The whole car with {quarter}'s actuator at each corner and a {controller} designed for "
                            "each corner's station" if per_corner
                       else f"The whole car with {quarter}'s actuator and law at each corner")
        files = [write_parameter_set(folder / f"{PLANT}.ssv", configuration, description, parameter_set(car)),
                 write_parameter_set(folder / f"{ROAD}.ssv", configuration, description, road)]
        copies = [(source / "parameters" / quarter / "actuator.ssv", corner_instances(corner)[0]) for corner in CORNERS]
        if central:
            copies.append((own / f"{CENTRAL}.ssv", CENTRAL))
        else:
            copies += [(own / f"{corner_instances(corner)[1]}.ssv" if per_corner
                        else source / "parameters" / quarter / "controller.ssv", corner_instances(corner)[1])
                       for corner in CORNERS]
        for ssv, instance in copies:
            document = etree.parse(str(ssv))
            document.getroot().set("name", configuration)  # the set's name: ecos chooses a set by it
            if ssv.parent != own:  # a set of the whole car's own keeps its description
                document.getroot().set("description", description)
            target = folder / f"{instance}.ssv"
            document.write(str(target), xml_declaration=True, encoding="UTF-8", pretty_print=True)
            files.append(target)
        written[configuration] = files
    return written
