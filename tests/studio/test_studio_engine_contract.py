"""The stand-in engine the timing tests use has the real engine's functions, with the same parameters."""

import inspect

import studio_fake_engine
from snnctl.studio import engine

FUNCTIONS = ("fit", "simulate", "simulate_keys", "save_session", "session_text", "load_session", "read_session",
             "warm_up")


def test_the_fake_engine_has_the_real_engines_signatures():
    for name in FUNCTIONS:
        real, fake = getattr(engine, name), getattr(studio_fake_engine, name)
        real_params = [(p.name, p.kind) for p in inspect.signature(real).parameters.values()]
        fake_params = [(p.name, p.kind) for p in inspect.signature(fake).parameters.values()]
        assert fake_params == real_params, name
