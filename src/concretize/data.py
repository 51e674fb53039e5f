"""The example domains embedded in the package (`concretize/data/`)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def data_path(*parts: str) -> Path:
    """Path of a file shipped in `concretize/data`."""
    return Path(str(resources.files("concretize").joinpath("data", *parts)))
