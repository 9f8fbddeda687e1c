"""Where the gallery writes its files: ``$SNNCTL_EXAMPLES_OUT`` or a fresh temporary folder (never the repo)."""

import os
import tempfile
from pathlib import Path


def out_dir():
    path = os.environ.get("SNNCTL_EXAMPLES_OUT")
    if path:
        p = Path(path)
        p.mkdir(parents=True, exist_ok=True)
        return p
    return Path(tempfile.mkdtemp(prefix="snnctl-examples-"))
