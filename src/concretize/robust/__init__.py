"""Robust planning (paper III.H, docs/spec.md §5 and §7): the candidate worlds, the exact robust planner and
the compilation to conformant probabilistic planning (Probabilistic-FF); `settings` holds their settings.
"""

COMPLETIONS = ("learned", "powerset")  # how start-state completions mu are made (robust/worlds.py)
