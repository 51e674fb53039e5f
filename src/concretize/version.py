"""The version of concretize: the lowest layer, imported by whatever writes or checks it."""

__version__ = "0.1.0"
