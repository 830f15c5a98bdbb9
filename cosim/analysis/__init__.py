"""The analyses on the runtime: the linear loop, the thesis's optimisation and chapter studies, sweeps,
the designs beyond the thesis and the trade-off study (see README.md)."""
