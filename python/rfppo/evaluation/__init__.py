"""Evaluation (``rfppo-eval``; docs/model.md section 9): the named planners (rfppo.planner_registry)
flown on a set of scenarios through ``rfppo.simulate``, the same physics and metrics for all, and
the paper's comparison written as report.json, report.md, figures and a 3-D view. One concept per
module:

- scenario_sets.py: the paper-table set and scenario files (Scenario.paper seeds and the named
  suites, rfppo.suites, are the others)
- flying.py: every scenario flown by every planner, one row per flight, the metrics' statistics
- jsbsim_verdicts.py: --fly, the routes flown by JSBSim, and their statistics
- provenance.py: versions, machine, the policy file's hash
- report.py: report.json's document and report.md's tables
- outputs.py: every file of a run written all or nothing
- cli.py: the command line
"""

from rfppo.evaluation.cli import main
from rfppo.evaluation.flying import METRIC_KEYS, aggregate, flight_rows, fly_all
from rfppo.evaluation.jsbsim_verdicts import JUDGE_KEYS, judge_aggregate, judge_all
from rfppo.evaluation.provenance import machine, versions
from rfppo.evaluation.report import PAPER_TABLE_I, build_report, report_markdown
from rfppo.evaluation.scenario_sets import SCENARIO_SETS, load_scenario_file, paper_table_scenarios
from rfppo.planner_registry import PLANNERS, make_controllers

__all__ = ["JUDGE_KEYS", "METRIC_KEYS", "PAPER_TABLE_I", "PLANNERS", "SCENARIO_SETS", "aggregate", "build_report",
           "flight_rows", "fly_all", "judge_aggregate", "judge_all", "load_scenario_file", "machine", "main",
           "make_controllers", "paper_table_scenarios", "report_markdown", "versions"]
