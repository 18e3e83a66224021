"""The paper study's report: the side-by-side table with the paper, the verdicts on issue 7's
questions, ``results/paper/README.md`` and the project README's section, all from
``summary.json``'s numbers."""

from studies.paper_report.comparison import _committed_benchmark_sentence, side_by_side
from studies.paper_report.render import render_readme_section, render_report

__all__ = [
    "_committed_benchmark_sentence",
    "render_readme_section",
    "render_report",
    "side_by_side",
]
