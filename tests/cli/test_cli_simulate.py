"""``snnctl simulate``: both backends, inputs, JSON, and exit status 2 on bad input."""

import json

import pytest

from snnctl.cli import main

B3 = "examples/words/fig2_b3.snn"


def test_step_response_json_same_on_both_backends(capsys, tmp_path):
    out = {}
    for backend in ("reference", "brian2"):
        assert main(["simulate", B3, "--input", "step:0.5", "--duration", "0.3", "--backend", backend,
                     "-o", str(tmp_path / f"{backend}.png"), "--json"]) == 0
        out[backend] = json.loads(capsys.readouterr().out)
        assert (tmp_path / f"{backend}.png").read_bytes()[:4] == b"\x89PNG"
    a, b = out["reference"], out["brian2"]
    assert a["backend"] == "reference" and b["backend"] == "brian2" and a["genome"] == [1, 1, 1, 1, 1, 50, 50]
    def same(d):
        return {k: v for k, v in d.items() if k not in ("backend", "output")}

    assert same(a) == same(b) and a["spike_counts"] and len(a["theta"]) == 300


def test_csv_input(tmp_path, capsys):
    f = tmp_path / "d.csv"
    f.write_text("time,angle\n0,0\n0.1,0.2\n0.2,0.4\n")
    assert main(["simulate", B3, "--input", str(f), "-o", str(tmp_path / "r.png")]) == 0


@pytest.mark.parametrize("argv,message", [
    (["--input", "wave:1"], "unknown kind 'wave'"),
    (["--input", "step:abc"], "'abc' is not a number"),
    (["--input", "step:0.5", "--duration", "-1"], "-1 is out of range"),
    (["--input", "step:0.5", "--backend", "nest"], "unknown simulator backend 'nest'"),
    (["--input", "{tmp}/nan.csv"], "NaN"),
])
def test_bad_input(argv, message, tmp_path, capsys):
    (tmp_path / "nan.csv").write_text("time,angle\n0,0\n0.1,nan\n")
    argv = ["simulate", B3, "-o", str(tmp_path / "r.png")] + [a.format(tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "r.png").exists()


@pytest.fixture(scope="module")
def fitted_file(tmp_path_factory):
    """A controller file of two walk DOFs (Fig. 2's B2 with facilitation and PSI, and B1), written without a search."""
    from snnctl.lang import format_word, genome_to_word
    from snnctl.motion import load_bundled
    from snnctl.search import ControllerEntry, ControllerSet, make_task, save_controllers

    walk = load_bundled("walk")
    entries = {}
    for i, (dof, genome) in enumerate({"RightElbow.z": (1, 0, 1, 1, 0, 15, 15),
                                       "RightKnee.z": (0, 0, 0, 0, 0, 1, 1)}.items()):
        task = make_task(walk, dof)
        entries[dof] = ControllerEntry(
            dof=dof, word=format_word(genome_to_word(list(genome)), layout="line"), genome=genome, error=None,
            trigger_times=tuple(map(float, task.triggers.times)),
            trigger_values=tuple(map(float, task.triggers.values)),
            seed=3 + i, gain=1.15, speed=0.9, scale=task.scale)
    path = tmp_path_factory.mktemp("fitted") / "walk.json"
    save_controllers(path, ControllerSet(entries=entries, motion="walk", duration=walk.duration))
    return path


def test_simulate_runs_a_fitted_controller_on_its_own_keys(fitted_file, capsys, tmp_path):
    from snnctl import Controller
    from snnctl.export import entry_target
    from snnctl.search import load_controllers

    png = tmp_path / "elbow.png"
    assert main(["simulate", "--controllers", str(fitted_file), "--dof", "RightElbow.z", "--json", "-o", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert png.read_bytes()[:4] == b"\x89PNG"
    cs = load_controllers(fitted_file)
    theta_d, theta0 = entry_target(cs.entries["RightElbow.z"], cs.dt)
    # the same θ as the library's Controller of that entry (its word, seed, gain, speed, scale and model)
    theta = Controller.from_file(fitted_file, "RightElbow.z")(theta_d, theta0)
    assert out["dof"] == "RightElbow.z" and out["seed"] == 3 and out["input"] == "the controller's own keys"
    assert out["theta"] == theta.tolist() and out["theta_d"] == theta_d.tolist()
    assert out["err"] < 0.5 and sum(out["spike_counts"].values()) > 50
    # and on another input: a step, through the same controller
    assert main(["simulate", "--controllers", str(fitted_file), "--dof", "RightKnee.z", "--input", "step:0.3",
                 "--duration", "0.2"]) == 0
    assert capsys.readouterr().out.startswith("RightKnee.z: reference: 200 steps, ERR ")


@pytest.mark.parametrize("argv, message", [
    (["--controllers", "{ctl}", "--dof", "RightElbo.z"],
     "--dof 'RightElbo.z': {ctl} has no controller for it (did you mean RightElbow.z?); its DOFs: RightElbow.z, "
     "RightKnee.z"),
    (["--controllers", "{ctl}"], "--controllers {ctl}: give --dof, one of its DOFs: RightElbow.z, RightKnee.z"),
    (["--controllers", "{ctl}", "--dof", "RightKnee.z", "--seed", "4"], "a fitted controller has its own seed"),
    (["--controllers", "{ctl}", "--dof", "RightKnee.z", B3], "give a WORD_FILE"),
    (["--controllers", "{tmp}/none.json", "--dof", "RightKnee.z"], "none.json"),
    ([B3, "--dof", "RightKnee.z"], "--dof RightKnee.z: only with --controllers FILE"),
    ([], "give a WORD_FILE (or - for standard input), or --controllers FILE --dof D"),
])
def test_simulate_controllers_bad_arguments(fitted_file, tmp_path, capsys, argv, message):
    argv = [a.replace("{ctl}", str(fitted_file)).replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snnctl simulate: error: ") and message.replace("{ctl}", str(fitted_file)) in err, err
    assert "Traceback" not in err
