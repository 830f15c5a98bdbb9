"""The analyses' default settings and the configuration names they start from.

Kept in one module that imports nothing, so that ``suspension --help`` shows them
without importing the analysis stack (SciPy, python-control). Each is used by the
module named beside it; the numbers are justified there.
"""

# cosim.analysis.frequency_response: sine dwells
DWELL_STEP = 1e-3  # s: with the default taylor2 coupling, within 0.006 dB of the analytic response (README)
DWELL_AMPLITUDE = 0.0254  # m: the SAE comfort limits are stated for a 1 in sine road (thesis ch. II)
FREQUENCY_RANGE = (0.5, 500.0, 31)  # rad/s lowest, highest, and the number of log-spaced points

# cosim.analysis.optimise: the ch. IV optimisation
# The readings of eq. 4.43 (cosim.analysis.linear.REFERENCE_MODELS, SPEC 5.7), and the one that the shipped
# thesis-ch4-optimised follows: its optimised design agrees with the thesis's remarks (the report shows both).
READINGS = ("constant", "scaled")
SHIPPED_READING = "constant"
HORIZON = 3.0  # s: the reference model's slowest pole (-4.43 /s) has decayed to 2e-6 by then
VERIFY_STEP = 1e-3  # s: co-simulated J within 2 % of the analytic J for the shipped stages

# cosim.analysis.chapter5: the ch. V study
# s: with the default taylor2 coupling, J co-simulated at this step is within 0.1 % of the hybrid
# monolithic solution (at most 0.084 % measured for the ch. V configurations at +-3 and +-4 in).
CH5_STEP = 1e-3
CH5_BASE = "thesis-ch4-optimised"  # the ch. IV design that ch. V starts from
# cosim.analysis.asymmetric_map: the (C3, C6) grid, thesis units. C3 from none to 1.4 times B + C1 of
# wheel-velocity feedback, C6 from a 36 % stiffer spring to K2 - C6 = 70 lb/ft; it holds both readings'
# stage-2 designs and the initial one.
MAP_C3 = (-300.0, -250.0, -200.0, -150.0, -100.0, -50.0, 0.0)  # lb s/ft
MAP_C6 = (-500.0, -200.0, 100.0, 400.0, 700.0, 1000.0, 1300.0)  # lb/ft
ASYMMETRIC, CANCELLATION = "thesis-ch5-asymmetric", "thesis-ch5-cancellation"
CANCELLATION_DIP, CANCELLATION_BUMP = "thesis-ch5-cancellation-dip", "thesis-ch5-cancellation-bump"

# cosim.analysis.design and cosim.analysis.tradeoff: beyond the thesis. The designs act on the car and
# the optimised actuator of DESIGN_BASE; the shipped ones, from comfort to road holding per family.
DESIGN_BASE = "thesis-ch4-optimised"
BEYOND = ("skyhook-comfort", "skyhook-hybrid", "skyhook-semi-active", "lqr-comfort", "lqr-balanced", "lqr-handling",
          "hinf-balanced")
THESIS_MARKED = ("passive", "thesis-ch4-initial", "thesis-ch4-optimised", "thesis-ch4-stage4")
TRADEOFF_FAMILIES = ("passive", "skyhook", "lqr", "hinf")  # cosim.analysis.tradeoff: the swept families
# cosim.analysis.full_car_tradeoff: the whole car's families, corner controllers against central ones
FULL_CAR_FAMILIES = ("passive", "corner-thesis", "corner-skyhook", "corner-lqr", "central-modal", "central-lqr")
# cosim.analysis.random_road: the ISO 8608 road of the trade-off study and of the designs' reports
ROAD_SPEED = 20.0  # m/s, 72 km/h
ROAD_CLASS = "C"
ROAD_SEED = 1
ROAD_PERIOD = 500.0  # m: the road's repeat length, run once after the warm-up
# cosim.analysis.design: the weights of the LQR and H-infinity designs (SI: 1 m/s2 of body acceleration
# weighs as 10 % of the thesis car's static wheel load, 314.6 N, as 5 cm of travel and as 2 kN of force),
# the H-infinity margin on the least gamma, and the skyhook settings of 'suspension design skyhook'
DESIGN_WEIGHTS = {"comfort": 1.0, "tire_load": 1.0 / 314.6 ** 2, "travel": 1.0 / 0.05 ** 2, "force": 1.0 / 2000.0 ** 2}
HINF_MARGIN = 1.2
# cosim.analysis.full_car_design: the whole car's LQR weighs its pitch and roll accelerations [s4/rad2] as the
# heave acceleration [s4/m2], and 1 m/s2 of it as 1 kN of dynamic load at a wheel (a quarter of a front wheel's
# static load). At the quarter car's tire-load weight, ten times this one, the design stiffens the car's warp
# (four times the springs' own) until the 1 ms co-simulation's coupling error on a road step is 0.3 % of its
# response; at this weight it is 0.03 % (tests/test_vehicle_control.py). The travel and force weights are
# DESIGN_WEIGHTS'.
FULL_CAR_WEIGHTS = {"heave": 1.0, "pitch": 1.0, "roll": 1.0, "tire_load": 1.0 / 1000.0 ** 2}
# cosim.analysis.metrics.full_car_metrics: the seat whose whole-body comfort (ISO 2631-1) the whole car's metrics
# give, (x forward, y to the left) from the centre of gravity [m]: a driver's seat of a left-hand-drive car,
# assumed a quarter metre ahead of the centre of gravity and 0.37 m to its left
SEAT_POSITION = (0.25, 0.37)
FULL_CAR_DESIGN_BASE = "full-car-thesis-ch4-optimised"  # the car and the corners' actuator of the central laws
# 'suspension design modal-skyhook': the modal form of skyhook-comfort (its c_sky at each corner, 0.75 of B replaced)
MODAL_SKYHOOK_DESIGN = {"sky": 4000.0, "ground": 4000.0, "blend": 1.0, "replaced": 0.75}
SKYHOOK_DESIGN = {"sky": 4000.0, "ground": 4000.0, "blend": 1.0, "mode": "active", "replaced": 0.5}


# The sweep's road inputs (cosim.analysis.sweep.Road.parse), SI units. On the whole car's
# TwoTrackRoad a bump or pothole is on the left track, a hump across both, a sine in phase on both
# tracks, a CSV road the same file on both; hump is the two-track road's only.
ROAD_FORMS = ("step:HEIGHT[:TIME]", "sine:AMPLITUDE:FREQUENCY", "iso8608:CLASS:SPEED[:SEED]",
              "bump:HEIGHT:LENGTH:SPEED", "pothole:DEPTH:LENGTH:SPEED", "hump:HEIGHT:LENGTH:SPEED", "csv:FILE[:SPEED]")
