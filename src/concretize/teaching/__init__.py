"""Active teaching (beyond the paper, docs/spec.md §3 and §5): which demonstration to ask the teacher for
next, ranked by the candidate weight it is expected to rule out (`suggest`).
"""
