"""snnctl.Controller: fit, call, file round trip and exports agree with the functions underneath."""

import numpy as np
import pytest

import snnctl
from snnctl.errors import SearchError
from snnctl.export import entry_graph, entry_target
from snnctl.motion import load_bundled
from snnctl.search import SearchSettings, fit_dof, load_controllers, make_task, simulate_controller, with_drive
from snnctl.sim import DEFAULT_PARAMS


def test_fit_is_fit_dof_and_call_is_simulate_controller():
    walk = load_bundled("walk")
    ctl = snnctl.Controller.fit(walk, "LeftKnee.z", SearchSettings.preset("refine", limit=12))
    task = make_task(walk, "LeftKnee.z")
    r = fit_dof(task, SearchSettings.preset("refine", limit=12))
    assert (ctl.genome, ctl.gain, ctl.speed, ctl.scale, ctl.error, ctl.lead) == \
        (r.genome, r.gain, r.speed, r.scale, r.error, r.lead)
    task = with_drive(task, r.drive, r.lead, r.ease)  # the drive the fit chose (its lead is tuned, its ease fitted)
    theta = ctl(task.target, theta0=task.reference[0])
    assert np.array_equal(theta, r.theta)  # the fit's own θ, from the object
    again = simulate_controller(snnctl.parse_word(r.word), task.target, theta0=task.reference[0], seed=r.seed,
                                gain=r.gain, speed=r.speed, scale=r.scale)
    assert np.array_equal(theta, again)
    assert "genome=" in repr(ctl) and ctl.word == snnctl.format_word(snnctl.parse_word(r.word), layout="line")


def test_from_file_matches_the_file(controller_file):
    ctl = snnctl.Controller.from_file(controller_file, "LeftKnee.z")
    e = load_controllers(controller_file).entries["LeftKnee.z"]
    assert (ctl.word, ctl.seed, ctl.gain, ctl.speed, ctl.scale) == (e.word, e.seed, e.gain, e.speed, e.scale)
    assert ctl.to_entry() == e
    target, theta0 = entry_target(e, DEFAULT_PARAMS.dt)
    ref = snnctl.sim.simulate([entry_graph(e)], target[None], theta0=theta0, spikes=False).theta[0]
    assert np.array_equal(ctl(target, theta0), ref)
    with pytest.raises(SearchError, match="no controller for DOF 'Nose.x'"):
        snnctl.Controller.from_file(controller_file, "Nose.x")


def test_exports(controller_file, tmp_path):
    from snnctl.export.nir import simulate_nir

    ctl = snnctl.Controller.from_file(controller_file, "RightHip.z")
    g = ctl.to_nir()
    target = np.linspace(0.0, 0.5, 300)
    assert np.array_equal(simulate_nir(g, target)["theta"], ctl(target))
    text = ctl.to_brian2_script(tmp_path / "hip.py")
    assert (tmp_path / "hip.py").read_text() == text and "'RightHip.z'" in text
    assert "python hip.py" in text and "python script.py" not in text  # the usage names the file written
    dyn = snnctl.Controller.from_file(controller_file, "RightElbow.z")
    with pytest.raises(snnctl.errors.ExportError, match="'RightElbow.z'"):
        dyn.to_nir()
    assert "snnctl_dynamic" in dyn.to_nir(extensions=True).nodes["motor"].metadata
