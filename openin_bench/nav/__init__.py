"""Harness-side navigation: the privileged ground-truth navgrid (agents never see it)."""
