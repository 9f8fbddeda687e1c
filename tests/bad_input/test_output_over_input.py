"""No output ever replaces an input: the same path, a symbolic or hard link to it, a folder output holding it under
the name an output would take; a name ending in a separator is a folder; devices, fifos and folders are neither
read nor replaced. Each case is refused before any work, with one line, and changes no file.

Outputs that are devices are tested through a symbolic link to ``/dev/null`` in the case's folder, never
``/dev/null`` itself: were the check to fail, the rename would replace the link, not the machine's device.
"""

import os

import pytest
from bad_input_cases import case, case_timeout, check, fitted_fixture, snapshot, word_file_fixture  # noqa: F401

from snnctl.motion import bundled_path, load_bundled, write_bvh

WALK = str(bundled_path("walk"))
CTL = ["{tmp}/c.json"]

OVER_AN_INPUT = [
    case("export-graph-named-as-the-controllers", ["export", "{tmp}/RightKnee.z.json", "--format", "graph", "-o",
                                                   "{tmp}"], "RightKnee.z.json", "also an input"),
    case("export-nir-over-a-hard-link", ["export", *CTL, "--format", "nir", "-o", "{tmp}/nirout"],
         "RightKnee.z.nir", "also an input"),
    case("export-brian2-over-a-symlink", ["export", *CTL, "--format", "brian2", "-o", "{tmp}/pyout"],
         "LeftHip.z.py", "also an input"),
    case("export-index-over-the-controllers", ["export", *CTL, "--format", "graph", "-o", "{tmp}/idx"],
         "snnctl-export.json", "also an input"),
    case("convert-over-its-input", ["motion", "convert", "{tmp}/walk.bvh", "{tmp}/walk.bvh"], "also an input"),
    case("convert-over-its-input-dot", ["motion", "convert", "{tmp}/walk.bvh", "{tmp}/./walk.bvh"], "also an input"),
    case("convert-over-a-symlink", ["motion", "convert", "{tmp}/walk.bvh", "{tmp}/link.bvh"], "also an input"),
    case("convert-over-a-hard-link", ["motion", "convert", "{tmp}/walk.bvh", "{tmp}/hard.bvh"], "also an input"),
    case("convert-over-the-bundled-clip", ["motion", "convert", "walk", "{walk}"], "also an input"),
    case("fit-over-a-hard-link-to-the-motion", ["fit", "{tmp}/walk.bvh", "--no-progress", "-o", "{tmp}/hard.bvh"],
         "also an input"),
    case("reconstruct-over-a-symlink-to-the-motion", ["reconstruct", *CTL, "{tmp}/walk.bvh", "-o", "{tmp}/link.bvh"],
         "also an input"),
    case("reconstruct-report-over-the-controllers", ["reconstruct", *CTL, "walk", "-o", "{tmp}/r.bvh", "--report",
                                                     "{tmp}/rep"], "report.md", "also an input"),
    case("reconstruct-report-is-the-output", ["reconstruct", *CTL, "walk", "-o", "{tmp}/r.bvh", "--report",
                                              "{tmp}/r.bvh"], "also the -o file"),
    case("simulate-over-a-hard-link-to-the-word", ["simulate", "{tmp}/w.snn", "-o", "{tmp}/wordlink.png"],
         "also an input"),
    case("triggers-over-a-hard-link-to-the-motion", ["motion", "triggers", "{tmp}/walk.bvh", "--dof", "RightKnee.z",
                                                     "-o", "{tmp}/plot.png"], "also an input"),
]

A_FOLDER = [
    case("fit-output-ends-with-a-separator", ["fit", "walk", "--no-progress", "-o", "{tmp}/new/"],
         "new/: ends with a path separator, so it names a folder"),
    case("fit-output-ends-with-dot", ["fit", "walk", "--no-progress", "-o", "{tmp}/new/."], "names a folder"),
    case("reconstruct-output-ends-with-a-separator", ["reconstruct", *CTL, "walk", "-o", "{tmp}/new.bvh/"],
         "names a folder"),
    case("convert-output-ends-with-a-separator", ["motion", "convert", "walk", "{tmp}/new.bvh/"], "names a folder"),
    case("simulate-output-ends-with-a-separator", ["simulate", "{tmp}/w.snn", "-o", "{tmp}/new.png/"],
         "names a folder"),
    case("triggers-output-ends-with-a-separator", ["motion", "triggers", "walk", "--dof", "RightKnee.z", "-o",
                                                   "{tmp}/new.png/"], "names a folder"),
]

DEVICES_AND_FIFOS = [
    case("fit-output-device", ["fit", "walk", "--no-progress", "-o", "{tmp}/null.bvh"], "null.bvh: is a device"),
    case("convert-output-device", ["motion", "convert", "walk", "{tmp}/null.bvh"], "is a device"),
    case("reconstruct-output-device", ["reconstruct", *CTL, "walk", "-o", "{tmp}/null.bvh"], "is a device"),
    case("triggers-output-device", ["motion", "triggers", "walk", "--dof", "RightKnee.z", "-o", "{tmp}/null.png"],
         "is a device"),
    case("simulate-output-fifo", ["simulate", "{tmp}/w.snn", "-o", "{tmp}/fifo"], "fifo: is a fifo"),
    case("convert-output-fifo", ["motion", "convert", "walk", "{tmp}/fifo"], "is a fifo"),
    case("export-output-device", ["export", *CTL, "--format", "graph", "-o", "{tmp}/null.bvh"], "is not a folder"),
    case("demo-out-device", ["demo", "--out", "{tmp}/null.bvh"], "is not a folder"),
    case("export-input-device", ["export", "/dev/null", "--format", "graph", "-o", "{tmp}/out"],
         "/dev/null: is a device, not a controller file"),
    case("export-input-fifo", ["export", "{tmp}/fifo", "--format", "graph", "-o", "{tmp}/out"], "is a fifo"),
    case("export-input-folder", ["export", "{tmp}/nirout", "--format", "graph", "-o", "{tmp}/out"], "is a folder"),
    case("fit-input-device", ["fit", "/dev/null", "--no-progress", "-o", "{tmp}/x.json"],
         "/dev/null: is a device, not a motion file"),
    case("fit-input-fifo", ["fit", "{tmp}/fifo", "--no-progress", "-o", "{tmp}/x.json"], "is a fifo"),
    case("fit-family-with-a-folder", ["fit", "walk", "{tmp}/nirout", "--no-progress", "-o", "{tmp}/x.json"],
         "is a folder, not a motion file"),
    case("convert-input-device", ["motion", "convert", "/dev/null", "{tmp}/x.bvh"], "is a device"),
    case("convert-input-fifo", ["motion", "convert", "{tmp}/fifo", "{tmp}/x.bvh"], "is a fifo"),
    case("info-input-fifo", ["motion", "info", "{tmp}/fifo"], "is a fifo"),
    case("reconstruct-controllers-device", ["reconstruct", "/dev/null", "walk", "-o", "{tmp}/r.bvh"],
         "is a device, not a controller file"),
    case("reconstruct-motion-fifo", ["reconstruct", *CTL, "{tmp}/fifo", "-o", "{tmp}/r.bvh"], "is a fifo"),
    case("simulate-word-device", ["simulate", "/dev/null"], "is a device, not a word file"),
    case("simulate-word-fifo", ["simulate", "{tmp}/fifo"], "is a fifo"),
    case("simulate-word-folder", ["simulate", "{tmp}/nirout"], "is a folder"),
    case("simulate-csv-device", ["simulate", "{tmp}/w.snn", "--input", "/dev/null"], "is a device, not a CSV file"),
]

EMPTY_AND_NUL = [
    case("fit-motion-empty", ["fit", "", "-o", "{tmp}/x.json"], "a motion name is empty"),
    case("fit-output-empty", ["fit", "walk", "--no-progress", "-o", ""], "the output file name is empty"),
    case("reconstruct-output-empty", ["reconstruct", *CTL, "walk", "-o", ""], "the output file name is empty"),
    case("convert-output-empty", ["motion", "convert", "walk", ""], "the output file name is empty"),
    case("export-output-empty", ["export", *CTL, "--format", "graph", "-o", ""], "the output folder name is empty"),
    case("fit-output-nul", ["fit", "walk", "--no-progress", "-o", "{tmp}/a\0b.json"], "NUL character"),
    case("simulate-input-empty", ["simulate", "{tmp}/w.snn", "--input", ""], "unknown kind ''"),
]


@pytest.fixture(scope="module")
def walk_bvh(tmp_path_factory):
    p = tmp_path_factory.mktemp("bvh") / "walk.bvh"
    write_bvh(load_bundled("walk"), p)
    return p.read_bytes()


@pytest.fixture
def linked(tmp_path, fitted, word_file, walk_bvh):
    """Inputs, and links to them where outputs would go."""
    t = tmp_path
    for name in ("c.json", "RightKnee.z.json"):
        (t / name).write_bytes(fitted.read_bytes())
    (t / "w.snn").write_bytes(word_file.read_bytes())
    (t / "walk.bvh").write_bytes(walk_bvh)
    (t / "link.bvh").symlink_to(t / "walk.bvh")
    (t / "hard.bvh").hardlink_to(t / "walk.bvh")
    (t / "plot.png").hardlink_to(t / "walk.bvh")
    (t / "wordlink.png").hardlink_to(t / "w.snn")
    for folder, name, how in (("nirout", "RightKnee.z.nir", "hard"), ("pyout", "LeftHip.z.py", "sym"),
                              ("idx", "snnctl-export.json", "hard"), ("rep", "report.md", "sym")):
        (t / folder).mkdir()
        link = t / folder / name
        link.hardlink_to(t / "c.json") if how == "hard" else link.symlink_to(t / "c.json")
    (t / "null.bvh").symlink_to(os.devnull)
    (t / "null.png").symlink_to(os.devnull)
    os.mkfifo(t / "fifo")
    return t


@pytest.mark.parametrize("c", OVER_AN_INPUT + A_FOLDER + DEVICES_AND_FIFOS + EMPTY_AND_NUL)
def test_refused_before_any_work(c, linked, capsys):
    check(c, linked, capsys, walk=WALK)
    assert not (linked / "new").exists() and not (linked / "new.bvh").exists() and not (linked / "out").exists()
    assert (linked / "null.bvh").is_symlink() and os.path.exists(os.devnull)
    assert (linked / "fifo").is_fifo()


def test_the_links_are_what_the_cases_say(linked):
    assert snapshot(linked)["link.bvh"] == snapshot(linked)["walk.bvh"]
    assert os.path.samefile(linked / "nirout" / "RightKnee.z.nir", linked / "c.json")
    assert (linked / "pyout" / "LeftHip.z.py").is_symlink()
