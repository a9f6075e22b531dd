"""Names of a package that load on first use (PEP 562), so importing the package stays cheap."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Collection, Mapping
from typing import Any


def lazy_names(package: str, where: Mapping[str, str], submodules: Collection[str] = (),
               ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A module ``__getattr__`` and ``__dir__`` for ``package``: ``where`` maps each name to its module.

    The first access imports the module and keeps the value in the package,
    so later accesses are plain attribute look-ups; ``dir()`` lists the names.
    ``submodules`` are the package's own modules that load the same way, so
    that ``import pfik; pfik.passages.horn(6)`` works without importing
    ``pfik.passages`` first (as ``scipy.linalg`` does after ``import scipy``).

    Examples
    --------
    >>> getattr_, dir_ = lazy_names("pfik", {"sqrt": "math"})
    >>> getattr_("sqrt")(4.0)
    2.0
    """

    def __getattr__(name: str) -> Any:
        if name in where:
            value = getattr(importlib.import_module(where[name]), name)
            setattr(sys.modules[package], name, value)
            return value
        if name in submodules:  # importing it sets the package's attribute
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(where)

    return __getattr__, __dir__
