"""The master's coupling schemes by name (described in cosim.runtime.master), in a module that
imports nothing, so that ``suspension simulate --help`` lists them without loading the runtime."""

COUPLINGS = ("taylor2", "taylor1", "gauss-seidel", "jacobi")
DEFAULT_COUPLING = "taylor2"
# The highest derivative of each exchanged output that a scheme passes on (0: values only).
EXCHANGED_ORDER = {"taylor2": 2, "taylor1": 1, "gauss-seidel": 0, "jacobi": 0}
