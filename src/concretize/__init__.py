"""concretize: domain concretization from examples, and robust planning.

Recovers predicates missing from a typed STRIPS domain from optimal teacher
traces (Sharma, Medikeri and Zhang), then plans for the highest probability of
success over the candidate models.
"""

__version__ = "0.1.0"
