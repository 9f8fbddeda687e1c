"""Build the Blender add-on zip: ``python blender/build.py --out dist`` writes ``dist/snnctl_blender-VERSION.zip``.

One folder, ``snnctl_blender/``, at the top of the zip: Blender 4.2+ installs it as an extension (its
``blender_manifest.toml``, Preferences > Get Extensions > Install from Disk, or
``bpy.ops.extensions.package_install_files``), and its ``bl_info`` lets the same zip install as a legacy add-on
(``bpy.ops.preferences.addon_install``). Entries are sorted and dated 1980-01-01, so the same sources give the same
bytes.
"""

from __future__ import annotations

import argparse
import re
import sys
import zipfile
from pathlib import Path

__all__ = ["build", "main"]

HERE = Path(__file__).resolve().parent
PACKAGE = HERE / "snnctl_blender"


def build(out_dir: Path) -> Path:
    """Write the zip into ``out_dir``; returns its path."""
    manifest = (PACKAGE / "blender_manifest.toml").read_text(encoding="utf-8")
    version = re.search(r'^version = "([^"]+)"', manifest, re.MULTILINE)
    if version is None:
        raise SystemExit(f"{PACKAGE / 'blender_manifest.toml'}: no version line")
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / f"snnctl_blender-{version.group(1)}.zip"
    files = sorted(p for p in PACKAGE.rglob("*") if p.is_file() and "__pycache__" not in p.parts
                   and p.suffix not in (".pyc", ".pyo"))
    tmp = out.with_name(out.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for p in files:
            info = zipfile.ZipInfo(p.relative_to(HERE).as_posix(), date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            z.writestr(info, p.read_bytes())
    tmp.replace(out)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="dist", help="folder for the zip (default dist)")
    args = parser.parse_args(argv)
    print(f"wrote {build(Path(args.out))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
