"""Classical planning on ground tasks: grounding, generous and strict execution, the admissible
heuristics, the builtin A*, Fast Downward and SymK, behind one planner interface.
"""

PLANNERS = ("builtin", "fd", "symk", "auto")  # the optimal planners (planning/backends.py)
