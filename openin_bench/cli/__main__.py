"""``python -m openin_bench.cli``."""

from . import app

app()
