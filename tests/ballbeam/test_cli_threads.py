"""The ballbeam command keeps OpenBLAS on one thread unless the environment says otherwise."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# main() runs `design` (which imports numpy and scipy, whose OpenBLAS reads the variable at
# import), then the child reports the variable as main() left it
_CHILD = """
import os, sys
from ballbeam.cli import main
assert "numpy" not in sys.modules, "ballbeam.cli imported numpy before main()"
rc = main(["design"])
print("OPENBLAS_NUM_THREADS=" + str(os.environ.get("OPENBLAS_NUM_THREADS")), "rc=" + str(rc))
"""


def _run(extra_env: dict, cwd: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    env.update(extra_env)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, env=env,
                         cwd=cwd, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip().splitlines()[-1]


def test_one_blas_thread_by_default_and_the_users_setting_kept(tmp_path):
    """Why one: OpenBLAS's workers spin ~0.1 s after each threaded call and took the core the
    renderer's second thread needs in the demo's first frames (``ballbeam.cli._one_blas_thread``).
    The variable must be set before numpy is imported, i.e. by main() itself; a user's own
    setting wins."""
    assert _run({}, tmp_path) == "OPENBLAS_NUM_THREADS=1 rc=0"
    assert _run({"OPENBLAS_NUM_THREADS": "2"}, tmp_path) == "OPENBLAS_NUM_THREADS=2 rc=0"
