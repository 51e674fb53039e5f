"""The teacher's side (paper III.D, docs/spec.md §1-2): M~ as a projection of M*, teacher traces and trace
directories, and a plan judged in the true model M*.
"""
