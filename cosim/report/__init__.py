"""Plots and the thesis report on the analyses (see README.md)."""
