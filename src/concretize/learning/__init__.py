"""Model-space search (paper III.E-G): canonical models, the model test C1-C3, SS repairs,
the BF / SS / OS searches and the weighted candidate set on disk.
"""
