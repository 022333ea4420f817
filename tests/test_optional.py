"""The suite without the optional dependencies: PS tests skip without CasADi, RL tests without SB3."""

import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).parent
RUN = """
import sys
for name in sys.argv[1].split(","):
    sys.modules[name] = None  # import name now raises ImportError, as if it were not installed
import pytest
sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", "-m", "not slow", "-x", *sys.argv[2:]]))
"""


@pytest.mark.slow
@pytest.mark.parametrize("blocked", ["casadi", "stable_baselines3,torch"])
def test_the_suite_passes_without(blocked):
    r = subprocess.run([sys.executable, "-c", RUN, blocked, str(TESTS)], capture_output=True, text=True,
                       cwd=TESTS.parent)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "skipped" in r.stdout.splitlines()[-1]
