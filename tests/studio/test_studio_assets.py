"""Where the studio finds three.js: the installed package's copy first, then $SNNCTL_NODE_MODULES, then the checkout."""

import json
import runpy
from pathlib import Path

import pytest

from snnctl.errors import InputFileNotFoundError
from snnctl.studio import assets

ROOT = Path(__file__).resolve().parents[2]


def _fake_tree(folder):
    for rel in assets.VENDOR_FILES.values():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_text("// three.js")
    return folder


def test_the_package_copy_comes_first(tmp_path, monkeypatch):
    packaged = _fake_tree(tmp_path / "vendor")
    monkeypatch.setattr(assets, "PACKAGED_DIR", packaged)
    monkeypatch.setenv("SNNCTL_NODE_MODULES", str(_fake_tree(tmp_path / "env")))
    assert assets.find_node_modules(start=_fake_tree(tmp_path / "checkout").parent) == packaged.resolve()


def test_then_the_environment_then_the_checkout(tmp_path, monkeypatch):
    monkeypatch.setattr(assets, "PACKAGED_DIR", tmp_path / "absent")
    checkout = tmp_path / "checkout"
    _fake_tree(checkout / "node_modules")
    assert assets.find_node_modules(start=checkout) == (checkout / "node_modules").resolve()
    monkeypatch.setenv("SNNCTL_NODE_MODULES", str(_fake_tree(tmp_path / "env")))
    assert assets.find_node_modules(start=checkout) == (tmp_path / "env").resolve()


def test_an_incomplete_copy_is_skipped_and_the_error_names_every_place(tmp_path, monkeypatch):
    partial = tmp_path / "vendor"
    (partial / "three" / "build").mkdir(parents=True)
    (partial / "three" / "build" / "three.module.js").write_text("//")
    monkeypatch.setattr(assets, "PACKAGED_DIR", partial)
    monkeypatch.delenv("SNNCTL_NODE_MODULES", raising=False)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputFileNotFoundError, match="npm install") as exc:
        assets.find_node_modules(start=tmp_path / "nowhere")
    assert str(partial) in str(exc.value) and "wheel" in str(exc.value)


def test_the_build_step_copies_the_served_files_and_the_licence_of_the_pinned_version(tmp_path):
    build = runpy.run_path(str(ROOT / "setup.py"), run_name="snnctl_build_step")  # defines, does not build
    files = build["asset_files"]()
    assert set(assets.VENDOR_FILES.values()) | {"three/LICENSE"} == set(files)
    lock = json.loads((ROOT / "package-lock.json").read_text())
    assert build["pinned_version"]() == lock["packages"]["node_modules/three"]["version"]
    assert json.loads((ROOT / "package.json").read_text())["dependencies"]["three"] == build["pinned_version"]()
    if (ROOT / "node_modules" / "three" / "LICENSE").is_file():  # after npm ci
        build["copy_assets"](tmp_path / "vendor")
        assert "MIT" in (tmp_path / "vendor" / "three" / "LICENSE").read_text()
        for rel in files:
            assert (tmp_path / "vendor" / rel).read_bytes() == (ROOT / "node_modules" / rel).read_bytes()
