"""Bad command-line options: argparse's usage errors and the range checks behind them, each a clean exit 2."""

import pytest
from bad_input_cases import case, case_timeout, check, fitted_fixture, word_file_fixture  # noqa: F401 - fixtures

BIG = "9" * 5000  # over Python's 4,300-digit limit of int()
OUT = ["-o", "{tmp}/out.json"]
FIT = ["fit", "walk", "--no-progress"]

CASES = [
    case("no-command", ["bogus"], "invalid choice"),
    case("fit-no-output", ["fit", "walk"], "required", "-o"),
    case("fit-seed-negative", FIT + OUT + ["--seed", "-1"], "--seed", "out of range"),
    case("fit-seed-huge", FIT + OUT + ["--seed", BIG], "--seed", "5,000 characters"),
    case("fit-seed-2**63", FIT + OUT + ["--seed", str(2**63)], "--seed", "out of range"),
    case("fit-seed-float", FIT + OUT + ["--seed", "1.5"], "--seed"),
    case("fit-seed-text", FIT + OUT + ["--seed", "zero"], "--seed"),
    case("fit-limit-huge", FIT + OUT + ["--limit", BIG], "--limit", "not a whole number"),
    case("fit-limit-0", FIT + OUT + ["--limit", "0"], "limit = 0 is out of range"),
    case("fit-limit-2000", FIT + OUT + ["--limit", "2000"], "limit = 2000 is out of range", "1568"),
    case("fit-limit-negative", FIT + OUT + ["--limit", "-5"], "out of range"),
    case("fit-eps-nan", FIT + OUT + ["--eps", "nan"], "--eps", "finite"),
    case("fit-eps-inf", FIT + OUT + ["--eps", "inf"], "--eps", "finite"),
    case("fit-eps-negative", FIT + OUT + ["--eps", "-0.1"], "eps = -0.1 is out of range"),
    case("fit-eps-2", FIT + OUT + ["--eps", "2"], "out of range"),
    case("fit-eps-huge-text", FIT + OUT + ["--eps", "1" * 5000], "--eps"),
    case("fit-eps-text", FIT + OUT + ["--eps", "small"], "--eps", "not a number"),
    case("fit-workers-0", FIT + OUT + ["--workers", "0"], "--workers", "out of range"),
    case("fit-workers-negative", FIT + OUT + ["--workers", "-2"], "--workers", "out of range"),
    case("fit-workers-1000", FIT + OUT + ["--workers", "1000"], "workers = 1000", "CPUs"),
    case("fit-workers-huge", FIT + OUT + ["--workers", BIG], "--workers"),
    case("fit-workers-and-scheduler", FIT + OUT + ["--workers", "1", "--scheduler", "tcp://127.0.0.1:1"],
         "not allowed with"),
    case("fit-scheduler-not-url", FIT + OUT + ["--scheduler", "not a url"], "not a Dask scheduler address"),
    case("fit-scheduler-empty", FIT + OUT + ["--scheduler", ""], "not a Dask scheduler address"),
    case("fit-scheduler-port-0", FIT + OUT + ["--scheduler", "tcp://127.0.0.1:0"], "not a Dask scheduler"),
    case("fit-scheduler-port-99999", FIT + OUT + ["--scheduler", "tcp://127.0.0.1:99999"], "not a Dask scheduler"),
    case("fit-scheduler-refused", FIT + OUT + ["--scheduler", "tcp://127.0.0.1:1"], "cannot reach"),
    case("fit-scheduler-no-port", FIT + OUT + ["--scheduler", "tcp://127.0.0.1"], "not a Dask scheduler"),
    case("fit-backend", FIT + OUT + ["--backend", "gpu"], "gpu"),
    case("fit-neighbourhood", FIT + OUT + ["--neighbourhood", "huge"], "neighbourhood 'huge' is unknown"),
    case("fit-dofs-unknown", FIT + OUT + ["--dofs", "Knee.q"], "Knee.q"),
    case("fit-dofs-empty-names", FIT + OUT + ["--dofs", "Nope.x,Also.y"], "Nope.x"),
    case("fit-motion-missing", ["fit", "{tmp}/none.bvh"] + OUT, "no such file"),
    case("fit-motion-not-bundled", ["fit", "strut"] + OUT, "not a bundled clip"),
    case("fit-units", ["fit", "walk", "--units", "furlong"] + OUT, "furlong"),
    case("fit-glob-nothing", ["fit", "{tmp}/*.bvh", "-o", "{tmp}/outdir"], "no motion files"),
    case("fit-empty-folder", ["fit", "{tmp}/clips", "-o", "{tmp}/outdir"], "no motion files",
         files={"clips/readme.md": "no clips here"}),
    case("reconstruct-missing-ctl", ["reconstruct", "{tmp}/none.json", "walk", "-o", "{tmp}/r.bvh"],
         "no such controller file"),
    case("reconstruct-no-output", ["reconstruct", "{ctl}", "walk"], "required"),
    case("reconstruct-backend", ["reconstruct", "{ctl}", "walk", "-o", "{tmp}/r.bvh", "--backend", "x"], "'x'"),
    case("reconstruct-other-skeleton", ["reconstruct", "{ctl}", "cmu_01_01", "-o", "{tmp}/r.bvh"], "has no DOF"),
    case("simulate-duration-1e9", ["simulate", "{word}", "--duration", "1e9"], "time steps", "over the limit"),
    case("simulate-duration-600-big-word", ["simulate", "{tmp}/big.snn", "--duration", "600"], "bytes recorded",
         "over the limit", files={"big.snn": "net theta_d -> theta { bus + { " + "ff eN => syn " * 50
                                  + "MN[1000] } bus - { ff eN => syn MN[1000] } }"}),
    case("simulate-duration-0", ["simulate", "{word}", "--duration", "0"], "--duration", "out of range"),
    case("simulate-duration-negative", ["simulate", "{word}", "--duration", "-1"], "out of range"),
    case("simulate-duration-nan", ["simulate", "{word}", "--duration", "nan"], "finite"),
    case("simulate-duration-inf", ["simulate", "{word}", "--duration", "inf"], "finite"),
    case("simulate-duration-huge", ["simulate", "{word}", "--duration", "1" * 400], "--duration"),
    case("simulate-seed-negative", ["simulate", "{word}", "--seed", "-1"], "--seed", "out of range"),
    case("simulate-seed-huge", ["simulate", "{word}", "--seed", BIG], "--seed"),
    case("simulate-theta0-nan", ["simulate", "{word}", "--theta0", "nan"], "--theta0", "finite"),
    case("simulate-input-kind", ["simulate", "{word}", "--input", "wave:1"], "unknown kind 'wave'"),
    case("simulate-input-amp", ["simulate", "{word}", "--input", "step:abc"], "'abc' is not a number"),
    case("simulate-input-nan", ["simulate", "{word}", "--input", "step:nan"], "step"),
    case("simulate-input-huge-number", ["simulate", "{word}", "--input", "step:" + "1" * 400], "step"),
    case("simulate-backend", ["simulate", "{word}", "--backend", "nest"], "unknown simulator backend 'nest'"),
    case("simulate-record-csv-nan", ["simulate", "{word}", "--input", "{tmp}/nan.csv"], "NaN",
         files={"nan.csv": "time,angle\n0,0\n0.1,nan\n"}),
    case("draw-seed-negative", ["draw", "{word}", "-o", "{tmp}/w.png", "--seed", "-3"], "--seed"),
    case("draw-seed-huge", ["draw", "{word}", "-o", "{tmp}/w.png", "--seed", BIG], "--seed"),
    case("draw-no-output", ["draw", "{word}"], "required"),
    case("demo-workers-0", ["demo", "--out", "{tmp}/demo", "--workers", "0"], "--workers"),
    case("demo-workers-1000", ["demo", "--out", "{tmp}/demo", "--workers", "1000"], "workers = 1000"),
]


@pytest.mark.parametrize("c", CASES)
def test_bad_option(c, tmp_path, capsys, fitted, word_file):
    check(c, tmp_path, capsys, ctl=fitted, word=word_file)
