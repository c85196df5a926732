"""Mutation testing of synth's core modules with mutmut, and the mutation score per module.

Usage (from the repository root, with the ``mutation`` extra installed: ``pip install -e '.[test,mutation]'``)::

    python tools/mutation.py                           # every core module: mutate, test, score
    python tools/mutation.py --module contact --module synth/model/damping.py
    python tools/mutation.py --jobs 2                  # worker processes (default 2)
    python tools/mutation.py --resume --module kkt     # only its mutants without a result yet (after an interruption)
    python tools/mutation.py --retest --module kkt     # ... and its survivors again (after adding tests)
    python tools/mutation.py --report                  # the scores of the last run, nothing run
    python tools/mutation.py --report --survivors      # ... and the diff of every surviving mutant

The core modules are ``only_mutate`` in ``[tool.mutmut]`` of pyproject.toml. mutmut (3.x) copies the tree to
``mutants/``, writes every mutant as a copy of its function behind a trampoline, records once which tests call
each function (the stats run over ``pytest_add_cli_args_test_selection``), and then runs, for each mutant, only
the tests that call the mutated function, forked from a warm process, fastest first, stopping at the first
failure. The score of a module is ``killed / (mutants - equivalent)``: a mutant that no test reaches counts as
surviving; the equivalent mutants (no test can tell them apart: same behaviour) are listed with their reasons in
``tools/equivalent_mutants.toml``, each pinned to the mutated line so that an entry goes stale (and the mutant
counts again) when the code changes. Exit status 1 when a module scores below ``--threshold`` (90 %).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import subprocess
import sys
import time
import tomllib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EQUIVALENT = ROOT / "tools" / "equivalent_mutants.toml"

#: mutmut's exit codes (mutmut/stats.py) grouped into what counts for the score.
KILLED = {1, 3, 24, -24, 36, 152, 255, -11, -9, 37}  # a failing test, a timeout, a crash, the type checker
SURVIVED = {0}
NO_TESTS = {5, 33}
SKIPPED = {34}


#: The test files run against each core module's mutants (globs, matched against a test's file): mutmut's stats
#: run records which tests call each function; of those, only the tests in these files run against the
#: function's mutants. The tests that call a low-level function from far away (a whole simulation of a problem
#: file for a KKT check) take the time and rarely tell more than the module's own tests.
TESTS_BY_MODULE: dict[str, list[str]] = {
    "synth/geometry/contact.py": ["tests/geometry/*", "tests/commands/test_closed_form*.py",
                                  "tests/commands/test_invariance.py", "tests/test_bad_inputs.py"],
    "synth/model/kinds/*": ["tests/geometry/*", "tests/model/*", "tests/test_bad_inputs.py"],
    "synth/geometry/cedge.py": ["tests/geometry/*", "tests/commands/test_closed_form*.py"],
    "synth/geometry/desired.py": ["tests/geometry/*", "tests/commands/test_closed_form*.py"],
    "synth/geometry/cone.py": ["tests/geometry/test_cone.py", "tests/commands/test_wedging.py"],
    "synth/geometry/detect.py": ["tests/geometry/test_detect*.py", "tests/analysis/test_simulation.py",
                                 "tests/test_bad_inputs.py"],
    "synth/commands/closed_form.py": ["tests/commands/test_closed_form*.py", "tests/commands/test_invariance.py",
                                      "tests/commands/test_presses.py"],
    "synth/commands/result.py": ["tests/commands/*"],
    "synth/commands/qp/*": ["tests/commands/*"],
    "synth/commands/degrade.py": ["tests/commands/*"],
    "synth/forward/*": ["tests/forward/*"],
    "synth/certify/*": ["tests/certify/*", "tests/commands/test_synthesis.py"],
    "synth/analysis/simulation.py": ["tests/analysis/test_simulation*.py", "tests/analysis/test_task.py"],
    "synth/io/problem_file.py": ["tests/io/*", "tests/test_bad_inputs.py"],
    "synth/model/*": ["tests/model/*", "tests/io/*", "tests/test_bad_inputs.py"],
}
STATS = ROOT / "mutants" / "mutmut-stats.json"
#: Every test mutmut recorded for each function, before :func:`restrict_tests` (a side file of this tool).
FULL = ROOT / "mutants" / "tests-by-function.full.json"


def test_globs(path: str) -> list[str]:
    """The test-file globs of a core module (the first matching key of :data:`TESTS_BY_MODULE`)."""
    for key, globs in TESTS_BY_MODULE.items():
        if fnmatch.fnmatch(path, key):
            return globs
    return ["tests/*"]


def restrict_tests(modules: list[str]) -> None:
    """Keep, in mutmut's recorded test associations, only each module's own test files (idempotent).

    The associations as mutmut recorded them are kept in :data:`FULL` (merged over runs, tests that no longer exist
    dropped), so that widening :data:`TESTS_BY_MODULE` needs no new stats run: the restriction is re-derived from
    them each time."""
    if not STATS.exists():
        return
    stats = json.loads(STATS.read_text("utf-8"))
    by_fn = stats["tests_by_mangled_function_name"]
    known = set(stats["duration_by_test"])
    full = json.loads(FULL.read_text("utf-8")) if FULL.exists() else {}
    for fn, tests in by_fn.items():
        full[fn] = sorted((set(full.get(fn, ())) | set(tests)) & known)
    FULL.write_text(json.dumps(full), "utf-8")
    prefixes = sorted(((dotted(m) + ".x", test_globs(m)) for m in modules), key=lambda x: -len(x[0]))
    for fn in by_fn:
        for prefix, globs in prefixes:
            if fn.startswith(prefix):
                by_fn[fn] = [t for t in full[fn] if any(fnmatch.fnmatch(t.split("::")[0], g) for g in globs)]
                break
    STATS.write_text(json.dumps(stats), "utf-8")


def unrun(path: str, survivors: bool = False) -> list[str]:
    """The mutants of one module without a result yet (and, with ``survivors``, those that survived)."""
    meta = ROOT / "mutants" / (path + ".meta")
    if not meta.exists():
        return [pattern(path)]
    again = {None} | ((SURVIVED | NO_TESTS) if survivors else set())
    return [k for k, v in json.loads(meta.read_text("utf-8"))["exit_code_by_key"].items() if v in again]


def core_modules() -> list[str]:
    """The core modules (``only_mutate`` of ``[tool.mutmut]``, globs expanded), as repository paths."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["tool"]["mutmut"]
    out: list[str] = []
    for pat in cfg["only_mutate"]:
        for p in sorted(ROOT.glob(pat)) if any(c in pat for c in "*?[") else [ROOT / pat]:
            rel = p.relative_to(ROOT).as_posix()
            if rel.endswith(".py") and rel not in out:
                out.append(rel)
    return out


def dotted(path: str) -> str:
    """``synth/model/kinds/__init__.py`` -> ``synth.model.kinds``; ``synth/geometry/contact.py`` ->
    ``synth.geometry.contact``."""
    mod = path[:-3].replace("/", ".")
    return mod[: -len(".__init__")] if mod.endswith(".__init__") else mod


def pattern(path: str) -> str:
    """The mutmut name pattern of every mutant of one module (mutant names are ``<module>.x_<function>...`` or
    ``<module>.xǁ<class>ǁ<method>...``)."""
    return dotted(path) + ".x*"


def select(modules: list[str], wanted: list[str]) -> list[str]:
    """The core modules matching each ``--module`` (a path, a glob, or a module's base name)."""
    out: list[str] = []
    for w in wanted:
        hits = [m for m in modules if m == w or fnmatch.fnmatch(m, w) or Path(m).stem == w
                or dotted(m) == w or fnmatch.fnmatch(Path(m).name, w)]
        if not hits:
            sys.exit(f"--module {w!r} matches no core module; the core modules are:\n  " + "\n  ".join(modules))
        out += [h for h in hits if h not in out]
    return out


@dataclass
class Equivalent:
    """An equivalent mutant: why, and the mutated line it was judged on."""

    reason: str
    line: str


def load_equivalents() -> dict[str, Equivalent]:
    """``tools/equivalent_mutants.toml``: one table per mutant name with ``reason`` and ``line``."""
    if not EQUIVALENT.exists():
        return {}
    data = tomllib.loads(EQUIVALENT.read_text("utf-8"))
    return {name: Equivalent(e["reason"], e["line"]) for name, e in data.items()}


def mutated_line(name: str, path: str) -> str:
    """The first added line of the mutant's diff (stripped), the key an equivalence is pinned to."""
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    for ln in get_diff_for_mutant(name, path=path).splitlines():
        if ln.startswith("+") and not ln.startswith("+++"):
            return ln[1:].strip()
    return ""


def diff(name: str, path: str) -> str:
    """The unified diff of one mutant against the original module."""
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    return get_diff_for_mutant(name, path=path)


@dataclass
class Score:
    """The outcome of one module's mutants."""

    module: str
    counts: Counter[str] = field(default_factory=Counter)
    survivors: list[str] = field(default_factory=list)
    stale: list[str] = field(default_factory=list)

    @property
    def judged(self) -> int:
        """The mutants that count for the score: killed, survived, or reached by no test."""
        return self.counts["killed"] + self.counts["survived"] + self.counts["no tests"]

    @property
    def score(self) -> float | None:
        """``killed / judged`` in percent; ``None`` when no mutant was judged (no score, not a perfect one)."""
        return 100.0 * self.counts["killed"] / self.judged if self.judged else None

    @property
    def complete(self) -> bool:
        """Whether every mutant has a result (a module with mutants not run has no score to quote yet)."""
        return not self.counts["not run"] and self.judged + self.counts["equivalent"] > 0


def scores(modules: list[str], equivalents: dict[str, Equivalent]) -> list[Score]:
    """Each module's counts from mutmut's result files (``mutants/<path>.meta``)."""
    out = []
    for path in modules:
        s = Score(path)
        meta = ROOT / "mutants" / (path + ".meta")
        if not meta.exists():
            s.counts["not run"] += 1
            out.append(s)
            continue
        codes = json.loads(meta.read_text("utf-8"))["exit_code_by_key"]
        for name, code in sorted(codes.items()):
            if code is None:
                s.counts["not run"] += 1
            elif code in KILLED:
                s.counts["killed"] += 1
            elif code in SKIPPED:
                s.counts["skipped"] += 1
            elif code in SURVIVED or code in NO_TESTS:
                eq = equivalents.get(name)
                if eq is not None and eq.line == mutated_line(name, path):
                    s.counts["equivalent"] += 1
                    continue
                if eq is not None:
                    s.stale.append(name)
                s.counts["survived" if code in SURVIVED else "no tests"] += 1
                s.survivors.append(name)
            else:
                s.counts["suspicious"] += 1
                s.survivors.append(name)
                s.counts["survived"] += 1
        out.append(s)
    return out


def _pct(x: float | None) -> str:
    """A score for the table: ``  -`` when there is none."""
    return f"{x:6.1f}%" if x is not None else f"{'-':>7}"


def print_table(rows: list[Score], threshold: float) -> bool:
    """Print the score table; whether every module has all its mutants judged and reaches ``threshold``. A module
    with mutants not run is marked (its score covers only the judged ones) and fails the check."""
    head = (f"{'module':44} {'mutants':>7} {'killed':>6} {'survived':>8} {'no tests':>8} {'equiv.':>6} "
            f"{'not run':>7} {'score':>7}")
    print(head)
    print("-" * len(head))
    ok = True
    tot: Counter[str] = Counter()
    for r in rows:
        c = r.counts
        tot.update(c)
        passed = r.complete and r.score is not None and r.score >= threshold
        if r.complete and r.score is None:  # every mutant equivalent
            passed = True
        flag = "" if passed else ("  (incomplete)" if c["not run"] else "  <--")
        if not sum(c.values()):  # mutmut made no mutant (e.g. its only function is decorated): nothing to score
            passed, flag = True, "  (no mutants)"
        ok &= passed
        print(f"{r.module:44} {sum(c.values()):7d} {c['killed']:6d} {c['survived']:8d} {c['no tests']:8d} "
              f"{c['equivalent']:6d} {c['not run']:7d} {_pct(r.score)}{flag}")
    judged = tot["killed"] + tot["survived"] + tot["no tests"]
    print("-" * len(head))
    print(f"{'all chosen modules':44} {sum(tot.values()):7d} {tot['killed']:6d} {tot['survived']:8d} "
          f"{tot['no tests']:8d} {tot['equivalent']:6d} {tot['not run']:7d} "
          f"{_pct(100.0 * tot['killed'] / judged if judged else None)}")
    return ok


def main(argv: list[str] | None = None) -> int:
    """Run mutmut on the chosen core modules (unless ``--report``) and print the score table; the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--module", action="append", default=[], metavar="M",
                    help="a core module (path, glob or base name); repeatable; default: every core module")
    ap.add_argument("--jobs", type=int, default=2, help="mutmut worker processes (default 2)")
    ap.add_argument("--resume", action="store_true", help="run only the chosen modules' mutants without a result yet")
    ap.add_argument("--retest", action="store_true",
                    help="as --resume, and run the survivors again (after adding tests)")
    ap.add_argument("--report", action="store_true", help="print the scores of the last run; run nothing")
    ap.add_argument("--survivors", action="store_true", help="print the diff of every surviving mutant")
    ap.add_argument("--threshold", type=float, default=90.0, help="the score every module must reach [%%]")
    args = ap.parse_args(argv)
    os.chdir(ROOT)  # mutmut reads pyproject.toml and mutants/ from the working directory

    modules = core_modules()
    chosen = select(modules, args.module) if args.module else modules
    if not args.report:
        # The stats pass first (which tests call which function; after a change of the tests only theirs, and the
        # results those tests may change are reset), with no mutant to run; then the associations are restricted to
        # each module's own tests, before any mutant runs.
        subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(args.jobs), "no-such-mutant"],
                       cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        restrict_tests(modules)
        cmd = [sys.executable, "-m", "mutmut", "run", "--max-children", str(args.jobs)]
        if args.resume or args.retest:
            names = [n for m in chosen for n in unrun(m, args.retest)]
        else:
            names = [pattern(m) for m in chosen]
        if not names:
            print("every chosen mutant has a result (--resume)")
        cmd += names
        print("$", " ".join(cmd[:8]), "..." if len(cmd) > 8 else "", flush=True)
        t0 = time.monotonic()
        rc = subprocess.run(cmd, cwd=ROOT).returncode if names else 0
        print(f"mutmut finished in {time.monotonic() - t0:.0f} s (exit {rc})", flush=True)
        if rc != 0:
            return rc
    rows = scores(chosen, load_equivalents())
    print()
    ok = print_table(rows, args.threshold)
    for r in rows:
        for name in r.stale:
            print(f"stale equivalence (the code changed; re-judge it): {name}")
    if args.survivors:
        for r in rows:
            for name in r.survivors:
                print(f"\n# {name}\n{diff(name, r.module)}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
