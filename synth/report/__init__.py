"""The comparison report of ``synth compare`` and the terminal texts: what synth shows a person.

- :mod:`.analyze`: one problem analysed (commands, outcomes, margins, closed loops) into plain data
  (:mod:`.results`: :class:`ProblemReport` and its parts, picklable for worker processes);
- :mod:`.run`: many problems in parallel, Ctrl-C safe, and the files written (HTML, Markdown, JSON, pictures);
- :mod:`.content`: what the report says (summary table, per-problem sections, observations) as blocks of the
  document model (:mod:`.document`), rendered by :mod:`.html` and :mod:`.markdown`; numbers by :mod:`.format`;
- :mod:`.plot`, :mod:`.plot3d`: the pictures (matplotlib Figures, no pyplot state);
- :mod:`.text`: the plain-text summaries of the command line.
"""

from synth.report.analyze import analyze_problem
from synth.report.results import ProblemReport, Report
from synth.report.run import build_report, run_all, write_report

__all__ = ["ProblemReport", "Report", "analyze_problem", "build_report", "run_all", "write_report"]
