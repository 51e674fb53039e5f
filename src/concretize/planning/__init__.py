"""Classical planning on ground tasks: grounding, generous and strict execution, the admissible
heuristics, the builtin A*, Fast Downward and SymK, behind one planner interface.
"""

# The registry of optimal planners, each a class with the `Planner` protocol of planning/backends.py: its name
# (for --planner and settings) -> where the class is ("module:Class", imported only when one is made) and its
# line in --planner's help. A new planner is a class in a module of its own and its line here.
PLANNERS: dict[str, tuple[str, str]] = {
    "builtin": ("concretize.planning.backends:BuiltinPlanner", "the in-process A* (builtin)"),
    "fd": ("concretize.planning.backends:FastDownwardPlanner", "Fast Downward's A* (fd)"),
    "symk": ("concretize.planning.backends:SymkPlanner", "SymK's symbolic search (symk)"),
    "auto": ("concretize.planning.backends:AutoPlanner", "auto: the in-process A* for a few expansions, then SymK"),
}
