"""The save/load pair shared by the Python classes that wrap a native object kept in a file."""

from __future__ import annotations

import os
from typing import Any, ClassVar, Self


class SavedNative:
    """Wraps a native object ``_native`` whose class ``_native_class`` reads and writes it.

    ``save(path)`` writes the native class's own versioned format; ``load(path)``
    reads it back into the wrapping class."""

    _native_class: ClassVar[Any]
    _native: Any

    def __init__(self, native: Any) -> None:
        self._native = native

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write to ``path`` in the versioned format :meth:`load` reads."""
        self._native.save(os.fspath(path))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Self:
        """Read a file written by :meth:`save`."""
        return cls(cls._native_class.load(os.fspath(path)))
