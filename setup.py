"""Build step for the studio's web assets and the user guides; all metadata is in pyproject.toml.

A wheel carries the three.js files the studio serves (``VENDOR_FILES`` and
``LICENSE_FILES`` of ``snnctl/studio/assets.py``) in ``snnctl/studio/vendor/``,
so an installed snnctl needs neither npm nor a checkout. They are copied, at
build time, from the npm package that package.json and package-lock.json pin:
from ``$SNNCTL_NODE_MODULES`` or the checkout's ``node_modules`` (``npm ci``),
or, when building from an sdist, from the copy the sdist carries. The version
found must be the pinned one. An editable install copies nothing: the checkout
serves its own ``node_modules``.

A wheel also carries the user guides (``docs/*.md`` and the pictures they show) in ``snnctl/docs/``, so that
what a report or a message points to is there without a checkout (:func:`snnctl._docs.guide`).

Byte-compiling is left to pip, which compiles an installed wheel: the build compiles nothing (bdist_wheel asks for
no compiling), and under ``PYTHONDONTWRITEBYTECODE`` setuptools would still print "byte-compiling is disabled,
skipping" for the nothing it had to do, so ``build_py`` and ``install_lib`` skip the call when no compiling was
asked for.
"""

import ast
import json
import os
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.command.install_lib import install_lib
from setuptools.command.sdist import sdist

ROOT = Path(__file__).resolve().parent
PACKAGED = Path("snnctl", "studio", "vendor")
GUIDES = Path("snnctl", "docs")


class AssetError(RuntimeError):
    """The three.js files cannot be found, or are not the pinned version."""


def asset_files():
    """The paths under node_modules that go into the package (read from assets.py without importing snnctl)."""
    tree = ast.parse((ROOT / "snnctl" / "studio" / "assets.py").read_text(encoding="utf-8"))
    found = {}
    for node in tree.body:
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and node.target.id in ("VENDOR_FILES", "LICENSE_FILES")):
            found[node.target.id] = ast.literal_eval(node.value)
    return sorted(set(found["VENDOR_FILES"].values()) | set(found["LICENSE_FILES"]))


def pinned_version(package="three"):
    lock = json.loads((ROOT / "package-lock.json").read_text(encoding="utf-8"))
    return lock["packages"][f"node_modules/{package}"]["version"]


def asset_source():
    """The folder (laid out like node_modules) to copy the assets from."""
    files = asset_files()
    tried = []
    candidates = [ROOT / PACKAGED]
    if os.environ.get("SNNCTL_NODE_MODULES"):
        candidates.append(Path(os.environ["SNNCTL_NODE_MODULES"]))
    candidates.append(ROOT / "node_modules")
    want = pinned_version()
    for c in candidates:
        tried.append(str(c))
        if not all((c / f).is_file() for f in files):
            continue
        have = json.loads((c / "three" / "package.json").read_text(encoding="utf-8"))["version"] \
            if (c / "three" / "package.json").is_file() else want
        if have != want:
            raise AssetError(f"{c / 'three'}: three.js {have}, but package-lock.json pins {want}; run `npm ci`")
        return c
    raise AssetError("three.js for the wheel not found in " + ", ".join(tried)
                     + ": run `npm ci` in the checkout first (or set SNNCTL_NODE_MODULES)")


def copy_assets(dest):
    src = asset_source()
    for f in asset_files():
        target = Path(dest) / f
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src / f, target)
    pkg = src / "three" / "package.json"
    if pkg.is_file():  # keeps the version with the files
        shutil.copyfile(pkg, Path(dest) / "three" / "package.json")


def guide_files():
    """The user guides a wheel carries: ``docs/*.md`` and the pictures beside them, relative to ``docs/``."""
    return sorted(p.name for p in (ROOT / "docs").iterdir() if p.suffix in (".md", ".png") and p.is_file())


def copy_guides(dest):
    for name in guide_files():
        Path(dest).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / "docs" / name, Path(dest) / name)


class BuildPy(build_py):
    def run(self):
        super().run()
        if not getattr(self, "editable_mode", False):
            copy_assets(Path(self.build_lib) / PACKAGED)
            copy_guides(Path(self.build_lib) / GUIDES)

    def byte_compile(self, files):
        if self.compile or self.optimize:
            super().byte_compile(files)


class InstallLib(install_lib):
    def byte_compile(self, files):
        if self.compile or self.optimize:
            super().byte_compile(files)


class SDist(sdist):
    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        copy_assets(Path(base_dir) / PACKAGED)


if __name__ == "__main__":  # setuptools runs this file as __main__; tests import the helpers above
    setup(cmdclass={"build_py": BuildPy, "install_lib": InstallLib, "sdist": SDist})
