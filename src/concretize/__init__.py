"""concretize: domain concretization from examples, and robust planning.

Recovers predicates missing from a typed STRIPS domain from optimal teacher
traces (Sharma, Medikeri and Zhang), then plans for the highest probability of
success over the candidate models.

    import concretize
    result = concretize.learn("traces/domain.pddl", "traces/", method="ss")
"""

from concretize.version import __version__ as __version__

__all__ = [
    "check",
    "compare",
    "compile_pff",
    "evaluate",
    "learn",
    "make_traces",
    "remove",
    "robust_plan",
    "solve",
    "suggest",
]


def __getattr__(name: str):
    # The API is imported on first use, so that `concretize --help` starts fast.
    if name in __all__:
        from concretize import api

        return getattr(api, name)
    raise AttributeError(name)
