"""Model-space search (paper III.E-G): canonical models, the model test C1-C3, SS repairs,
the search methods (`methods/`, a registry: BF, SS, OS) and the weighted candidate set on disk.
"""

# The bounds of a search by default (the paper's IPC setting), as LearnSettings and the CLI take them.
DEFAULTS = {"method": "ss", "max_arity": 2, "max_predicates": 2, "max_changes": 6, "init_facts": 0}
