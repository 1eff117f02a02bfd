"""Plots: the only place that imports matplotlib (with the Agg backend: no screen needed)."""
