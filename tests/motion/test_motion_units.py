"""Length units: the rule that picks a file's unit, the --length-unit override, bad values refused, glTF written
in metres and BVH kept in the input's units."""

import numpy as np
import pytest

from snnctl.cli import main
from snnctl.errors import ParameterError
from snnctl.motion import read_bvh, read_gltf, write_bvh
from snnctl.motion.units import LENGTH_UNITS, length_unit, parse_length_unit, skeleton_size, to_metres


def test_the_format_fixes_deepmimic_and_gltf_as_metres(tmp_path, walk):
    u = length_unit(walk)
    assert (u.metres, u.name, u.reason) == (1.0, "m", "the file format's unit")
    assert to_metres(walk) is walk  # nothing to convert
    path = tmp_path / "walk.glb"
    assert main(["motion", "convert", "walk", str(path)]) == 0
    np.testing.assert_allclose(read_gltf(path).skeleton.rest_pose(), walk.skeleton.rest_pose(), atol=1e-6)


def test_cmu_bvh_is_in_cmus_asf_unit(cmu):
    assert cmu.length_unit_m is None  # BVH does not say
    u = length_unit(cmu)
    # CMU's FAQ: ASF lengths × (1 / 0.45) × 2.54 / 100 are metres
    assert u.name == "cmu" and u.metres == pytest.approx(0.056444, abs=1e-6)
    assert "26.1 file units" in u.reason


@pytest.mark.parametrize("unit", ["m", "cm", "mm", "inch", "cmu"])
def test_a_bvh_written_in_each_unit_is_read_as_that_unit(tmp_path, cmu, unit):
    metres = to_metres(cmu)
    in_unit = to_metres(metres, 1.0 / LENGTH_UNITS[unit])  # the same figure, its lengths written in ``unit``
    path = tmp_path / f"{unit}.bvh"
    write_bvh(in_unit, path)
    back = read_bvh(path)
    assert length_unit(back).name == unit
    assert skeleton_size(to_metres(back).skeleton) == pytest.approx(skeleton_size(metres.skeleton), rel=1e-5)


@pytest.mark.parametrize("text, metres", [("m", 1.0), ("CM", 0.01), (" mm ", 0.001), ("inch", 0.0254),
                                          ("cmu", 0.0254 / 0.45), ("0.3048", 0.3048), ("1e-3", 0.001), (2, 2.0)])
def test_parse_length_unit(text, metres):
    assert parse_length_unit(text) == pytest.approx(metres)


@pytest.mark.parametrize("bad", ["furlong", "", "0", "-1", "nan", "inf", "1e400", "1e-12", "x" * 5000, True, None])
def test_bad_length_units_are_refused(bad):
    with pytest.raises(ParameterError, match="m, cm, mm, inch, cmu .* metres per file unit"):
        parse_length_unit(bad)


def test_the_override_wins(tmp_path, cmu, walk):
    u = length_unit(walk, "cm")  # even over a format's own unit
    assert (u.metres, u.name, u.reason) == (0.01, "cm", "given as cm")
    assert length_unit(cmu, "0.02").name == "custom"
    path = tmp_path / "cmu.glb"
    assert main(["motion", "convert", "cmu_01_01", str(path), "--length-unit", "inch"]) == 0
    assert skeleton_size(read_gltf(path).skeleton) == pytest.approx(skeleton_size(cmu.skeleton) * 0.0254, rel=1e-5)


def test_gltf_is_metres_and_bvh_keeps_the_input_units(tmp_path, cmu, capsys):
    glb, bvh = tmp_path / "cmu.glb", tmp_path / "cmu.bvh"
    assert main(["motion", "convert", "cmu_01_01", str(glb)]) == 0
    out = capsys.readouterr().out
    assert "lengths × 0.0564444 to metres" in out and "CMU's ASF unit" in out
    back = read_gltf(glb)
    assert back.length_unit_m == 1.0
    assert float(np.ptp(back.skeleton.rest_pose()[:, 1])) == pytest.approx(1.448, abs=1e-3)
    assert main(["motion", "convert", "cmu_01_01", str(bvh)]) == 0
    np.testing.assert_allclose(read_bvh(bvh).skeleton.rest_pose(), cmu.skeleton.rest_pose(), atol=1e-5)
    # a glTF made from the BVH in metres converts back to a BVH in metres: each output keeps its input's units
    assert main(["motion", "convert", str(glb), str(tmp_path / "metres.bvh")]) == 0
    np.testing.assert_allclose(read_bvh(tmp_path / "metres.bvh").skeleton.rest_pose(),
                               back.skeleton.rest_pose(), atol=1e-5)


@pytest.mark.parametrize("argv, fragment", [
    (["motion", "convert", "cmu_01_01", "{tmp}/a.glb", "--length-unit", "furlong"],
     "argument --length-unit: length unit 'furlong' is unknown: give m, cm, mm, inch, cmu"),
    (["motion", "convert", "cmu_01_01", "{tmp}/a.glb", "--length-unit", "-2"],
     "argument --length-unit: length unit '-2': metres per file unit must be a finite number"),
    (["motion", "convert", "cmu_01_01", "{tmp}/a.bvh", "--length-unit", "cm"],
     "--length-unit cm: applies to glTF output (.glb, .gltf), which is in metres; "),
    (["reconstruct", "{tmp}/none.json", "walk", "-o", "{tmp}/a.glb", "--length-unit", "parsec"],
     "argument --length-unit: length unit 'parsec' is unknown"),
    (["synthesize", "{tmp}/none.json", "{tmp}/k.csv", "-o", "{tmp}/a.glb", "--length-unit", "0"],
     "argument --length-unit: length unit '0'"),
])
def test_cli_refuses_bad_length_units(tmp_path, capsys, argv, fragment):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
    assert not list(tmp_path.glob("a.*"))  # nothing written
