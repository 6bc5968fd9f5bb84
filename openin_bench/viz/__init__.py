"""Figures: top-down maps, plots, videos."""
