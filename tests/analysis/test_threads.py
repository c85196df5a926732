"""One BLAS thread: synth.analysis.threads.pin_threads, in fresh processes (the libraries read their limits once)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

REPORT = ("import json, sys; from threadpoolctl import threadpool_info; "
          "print(json.dumps({'blas': sorted({i['num_threads'] for i in threadpool_info() "
          "if i['user_api'] == 'blas'}), 'threadpoolctl_before': BEFORE}))")


def _run(code: str, **env: str) -> dict:
    """Run ``code`` then REPORT in a new interpreter without any *_NUM_THREADS variable (plus ``env``)."""
    clean = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    clean.update(env)
    full = code + "\nBEFORE = 'threadpoolctl' in sys.modules\n" + REPORT
    out = subprocess.run([sys.executable, "-c", full], capture_output=True, text=True, cwd=ROOT, env=clean,
                         timeout=60, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_pinning_before_numpy_limits_its_blas_without_importing_threadpoolctl() -> None:
    """Pinned first (as the CLI does), numpy's BLAS loads with one thread and threadpoolctl is never imported."""
    r = _run("import sys\nfrom synth.analysis.threads import pin_threads\npin_threads()\nimport numpy")
    assert r == {"blas": [1], "threadpoolctl_before": False}


def test_pinning_after_numpy_limits_the_loaded_blas() -> None:
    """Pinned after numpy is loaded, its BLAS is limited to one thread through threadpoolctl."""
    r = _run("import sys, numpy\nfrom synth.analysis.threads import pin_threads\npin_threads()")
    assert r["blas"] == [1]


def test_a_thread_count_chosen_by_the_user_is_kept() -> None:
    """OPENBLAS_NUM_THREADS set by the user wins over the pin."""
    r = _run("import sys, numpy\nfrom synth.analysis.threads import pin_threads\npin_threads()",
             OPENBLAS_NUM_THREADS="2")
    assert r["blas"] == [2]


def test_the_cli_pins_before_running_a_command() -> None:
    """`synth` pins the threads of the command it runs (a BLAS loaded afterwards has one thread)."""
    code = ("import sys\nfrom synth.cli import main\ntry:\n    main(['check', 'problems/peg-at-chamfer.toml'])\n"
            "except SystemExit:\n    pass\nimport numpy")
    r = _run(code)
    assert r["blas"] == [1]
