"""Plots (matplotlib is imported only here, with the non-interactive Agg backend)."""
