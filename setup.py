"""Build hook: the wheel carries the shipped suites, scenes and baseline configs.

They live at the repository's top (``tasks/``, ``scenes/``, ``baselines/``, DESIGN.md section 2);
``build_py`` copies them into ``openin_bench/shipped/``, where ``openin_bench.datadirs`` finds
them in an installed package. Everything else is in ``pyproject.toml``.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

SHIPPED = {"tasks": ("*.yaml", "*.json.gz"), "scenes": ("*.json", "*.yaml"), "baselines": ("*.yaml",)}


class BuildWithShippedData(build_py):
    def run(self):
        super().run()
        for directory, patterns in SHIPPED.items():
            target = Path(self.build_lib) / "openin_bench" / "shipped" / directory
            target.mkdir(parents=True, exist_ok=True)
            for pattern in patterns:
                for path in sorted(Path(directory).glob(pattern)):
                    shutil.copy2(path, target / path.name)


setup(cmdclass={"build_py": BuildWithShippedData})
