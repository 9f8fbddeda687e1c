"""Type aliases shared by the package's annotations."""

from __future__ import annotations

import os
from typing import TypeAlias

__all__ = ["StrPath"]

#: A file or folder path as the public functions accept it: text or any :class:`os.PathLike` of text.
StrPath: TypeAlias = str | os.PathLike[str]
