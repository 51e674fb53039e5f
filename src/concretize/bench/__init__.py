"""The paper's evaluation (section IV) as a resumable benchmark harness.

`suites` names the configurations of a run, `runner` runs (configuration, method)
pairs in worker processes and appends one JSON record per finished pair, `report`
turns a results file into Table 1 and Fig. 2.
"""
