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
BLOCKED = ("casadi", "stable_baselines3,torch")


@pytest.mark.slow
def test_the_suite_passes_without_each_optional_dependency():
    """Both suites at once (each in its own process, one core each): the same checks in half the time."""
    runs = {blocked: subprocess.Popen([sys.executable, "-c", RUN, blocked, str(TESTS)], stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True, cwd=TESTS.parent)
            for blocked in BLOCKED}
    for blocked, proc in runs.items():
        out, err = proc.communicate()
        assert proc.returncode == 0, f"without {blocked}:\n" + out[-3000:] + err[-2000:]
        assert "skipped" in out.splitlines()[-1], f"without {blocked}: nothing skipped"
