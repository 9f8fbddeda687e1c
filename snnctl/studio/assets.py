"""Where the studio finds the three.js files it serves.

An installed wheel carries them in the package (``snnctl/studio/vendor/``,
laid out like ``node_modules``, with three.js's licence text), copied there at
build time from the npm package that ``package.json`` and
``package-lock.json`` pin; a checkout uses the ``node_modules`` that
``npm ci`` made. Nothing is ever fetched at run time.

Examples
--------
>>> sorted(VENDOR_FILES)[0]
'three/build/three.core.js'
>>> PACKAGED_DIR.name
'vendor'
"""

from __future__ import annotations

import os
from pathlib import Path

from snnctl.errors import InputFileNotFoundError

__all__ = ["VENDOR_FILES", "LICENSE_FILES", "PACKAGED_DIR", "find_node_modules"]

VENDOR_FILES: dict[str, str] = {
    "three/build/three.module.js": "three/build/three.module.js",
    "three/build/three.core.js": "three/build/three.core.js",
    "three/examples/jsm/controls/OrbitControls.js": "three/examples/jsm/controls/OrbitControls.js",
}
"""URL path under ``/vendor/`` → path under ``node_modules``: the only npm files served."""

LICENSE_FILES: tuple[str, ...] = ("three/LICENSE",)
"""Files under ``node_modules`` that go into the wheel with :data:`VENDOR_FILES` (not served)."""

PACKAGED_DIR: Path = Path(__file__).with_name("vendor")
"""The copy inside an installed package (absent in a checkout, which uses ``node_modules``)."""


def _complete(folder: Path) -> bool:
    return all((folder / rel).is_file() for rel in VENDOR_FILES.values())


def find_node_modules(start: str | os.PathLike | None = None) -> Path:
    """The folder holding three.js (laid out like ``node_modules``).

    Looked for, in order: the package's own copy (:data:`PACKAGED_DIR`, in an
    installed wheel); ``$SNNCTL_NODE_MODULES``; ``node_modules`` in `start`
    (default: the checkout snnctl was installed from, two folders above this
    package); ``node_modules`` in the current directory.

    Parameters
    ----------
    start : path-like, optional
        Folder whose ``node_modules`` to look in instead of the checkout's.

    Returns
    -------
    Path
        A folder in which every path of :data:`VENDOR_FILES` is a file.

    Raises
    ------
    InputFileNotFoundError
        None of the places holds every file; the message names them all and
        says to run ``npm install`` (or to install snnctl from a wheel).

    Examples
    --------
    >>> nm = find_node_modules()
    >>> (nm / "three/build/three.module.js").is_file()
    True
    """
    candidates = [PACKAGED_DIR]
    if os.environ.get("SNNCTL_NODE_MODULES"):
        candidates.append(Path(os.environ["SNNCTL_NODE_MODULES"]))
    here = Path(start) if start is not None else Path(__file__).resolve().parents[2]
    candidates += [here / "node_modules", Path.cwd() / "node_modules"]
    for c in candidates:
        if _complete(c):
            return c.resolve()
    raise InputFileNotFoundError(
        "three.js is not installed: looked for three/build/three.module.js in "
        + ", ".join(str(c) for c in candidates)
        + ". Run `npm install` in the snnctl checkout (the folder with package.json), set SNNCTL_NODE_MODULES, "
          "or install snnctl from a wheel (`make wheel`), which carries three.js.")
