"""Build and check the FMUs and the SSP archive: the component registry, the build, its
dependencies, the cross-check files and ``suspension validate`` (see README.md)."""
