"""A pytest plugin for the mutation runs (``-p tools.pytest_in_process``, set in ``[tool.mutmut]``): a test that
starts a subprocess is skipped, and Hypothesis does not shrink a failing example.

Under mutmut the modules under ``mutants/`` are megabytes of generated source (every mutant is a copy of its
function); a ``python -m synth`` subprocess recompiles them on every start and takes seconds, so those tests time
out or dominate the run. The same properties are checked in process by the other tests; the subprocess tests run
in the normal suite.

Against a mutant only *whether* a test fails matters: shrinking the failing example of a property test (many more
calls of the mutated code) makes the killing test run into mutmut's timeout instead.
"""

from __future__ import annotations

import subprocess
from typing import Any

import pytest
from hypothesis import Phase, settings

settings.register_profile("mutation", phases=[Phase.explicit, Phase.reuse, Phase.generate])
settings.load_profile("mutation")

_popen_init = subprocess.Popen.__init__


def _no_subprocess(self: Any, *args: Any, **kwargs: Any) -> None:
    pytest.skip("starts a subprocess: not run under mutation testing (tools/pytest_in_process.py)")


def pytest_runtest_setup(item: pytest.Item) -> None:
    """Make starting a subprocess skip the test."""
    subprocess.Popen.__init__ = _no_subprocess  # type: ignore[method-assign]


def pytest_runtest_teardown(item: pytest.Item) -> None:
    """Restore ``subprocess.Popen``."""
    subprocess.Popen.__init__ = _popen_init  # type: ignore[method-assign]
