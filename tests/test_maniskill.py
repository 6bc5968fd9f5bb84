"""The ManiSkill extra's cases (``maniskill_cases.py``) in an interpreter of their own.

ManiSkill's CPU backend holds one env per process (mani_skill/envs/sapien_env.py, line 249) and
SAPIEN's picture formats are process-wide, so after the harness's own renderers in this process
its envs fail; alone they pass. A fresh interpreter gives them the process a ManiSkill user has.
"""

import subprocess
import sys
from pathlib import Path


def test_maniskill_cases_in_their_own_process():
    cases = Path(__file__).with_name("maniskill_cases.py")
    res = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", str(cases)],
        capture_output=True,
        text=True,
        timeout=900,
        cwd=Path(__file__).parents[1],
    )
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]
    assert " passed" in res.stdout and "failed" not in res.stdout
