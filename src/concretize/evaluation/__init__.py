"""The paper's evaluation (section IV) as a resumable benchmark harness.

`generators` makes seeded problems, `configs` names the configurations (a domain with
removed predicates, its traces and tests), `suites` the configurations of a run,
`runner` runs (configuration, method) pairs on an executor (`executors`: worker processes
or Ray tasks) and appends one JSON record per finished pair to a results file (`results`),
`report` turns results files into Table 1 and Fig. 2, `teaching` runs the teaching curve.
The demonstrations behind `concretize demo` and `show` are in `concretize.demos`.
"""

from concretize.learning.methods import METHODS

# The methods of a suite: the registered searches (learning/methods/), the paper's OS (no restart on a dead end)
# beside ours, and the teaching curve (`teaching`: the configuration's own traces against those `concretize suggest`
# picks).
OS_PAPER = "os-paper"
TEACH = "teach"
SUITE_METHODS = (*METHODS, OS_PAPER, TEACH)
# Where a suite's pairs run: the runner's own worker processes, or Ray tasks (the `ray` extra).
EXECUTORS = ("local", "ray")
