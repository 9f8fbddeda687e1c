"""``snnctl studio``: the interactive studio in the browser (§4.5, Figs. 10–11)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from snnctl.cli._common import command_help

__all__ = ["register", "run", "DEMO_CONTROLLERS"]

DEMO_CONTROLLERS = Path("out") / "walk_controllers.json"
"""The controller file ``make demo`` writes; the studio starts from it when it opens the walk without a file."""


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``studio`` command to ``subparsers`` (the sub-parsers of ``snnctl``).

    Examples
    --------
    >>> sub = argparse.ArgumentParser(prog="snnctl").add_subparsers(dest="command")
    >>> register(sub)
    >>> args = sub.choices["studio"].parse_args(["walk", "--port", "0"])
    >>> args.motion, args.host, args.port, args.func is run
    ('walk', '127.0.0.1', 0, True)
    """
    p = subparsers.add_parser(
        "studio", help="open the interactive studio (3D reference and reconstruction, trigger editing, retraining)",
        **command_help(
            "Start a local web app to select joints, edit trigger points, retrain a DOF's controller and watch\n"
            "the reference and the reconstruction side by side in 3D. Open the printed address: it carries the\n"
            "launch token the studio requires (other web pages and other machines cannot drive it). With no\n"
            "motion and no --controllers, the studio opens the bundled walk and starts from\n"
            f"{DEMO_CONTROLLERS} when that file exists (what `make demo` writes).",
            "snnctl studio                                    # the bundled walk",
            "snnctl studio cmu_01_01 --controllers cmu.controllers.json",
            "snnctl studio walk --host 0.0.0.0 --port 9000   # reachable from other machines, token required",
            "snnctl studio --controllers walk.json --keyframes keys.csv   # new motion from keyframes"))
    p.add_argument("motion", nargs="?", default=None,
                   help="motion file (BVH, DeepMimic .txt/.json, ...) or a bundled clip name (default: walk)")
    p.add_argument("--controllers", metavar="FILE", default=None,
                   help="controller file to start from (if it exists) and to save to "
                        "(default: MOTION_NAME.controllers.json in the current folder)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default: 127.0.0.1, this machine only); any other address needs the token")
    p.add_argument("--port", type=int, default=8765, help="port (default: 8765; 0 picks a free one)")
    p.add_argument("--max-retrains", type=int, default=2, metavar="N", help="retrains allowed at once (default: 2)")
    p.add_argument("--retrain-seconds", type=float, default=0.9, metavar="S",
                   help="time budget of a retrain: the search stops before a generation that would overrun it "
                        "and keeps the best controller so far (default: 0.9)")
    p.add_argument("--keyframes", metavar="FILE", default=None,
                   help="start from keyframes (a time,dof,value table, as for `snnctl synthesize`): the controllers of "
                        "--controllers make the in-betweens on the skeleton of MOTION (default: the motion the "
                        "controllers were fitted on), and each keyed DOF's keyframes are its trigger points")
    p.add_argument("--units", choices=("deg", "rad"), default="deg",
                   help="angle units of the --keyframes table (default: deg)")
    p.add_argument("--no-token", action="store_true",
                   help="do not require the launch token (only with a loopback --host; other pages on this "
                        "machine's browser are still kept out by the Host and Origin checks)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``snnctl studio``: check the options, load the motion and controllers, serve the studio until stopped.

    Examples
    --------
    Options are checked before the server starts (here no server starts):

    >>> import contextlib
    >>> from snnctl.cli import main
    >>> with contextlib.redirect_stderr(sys.stdout):
    ...     main(["studio", "--port", "70000"])
    snnctl studio: error: --port 70000: must be between 0 and 65535
    2
    """
    import uvicorn

    from snnctl.errors import SearchError
    from snnctl.studio import _motion
    from snnctl.studio.app import create_app, find_node_modules
    from snnctl.studio.security import LOOPBACK_HOSTS, is_loopback

    if not 0 <= args.port <= 65535:
        raise SearchError(f"--port {args.port}: must be between 0 and 65535")
    if args.max_retrains < 1:
        raise SearchError(f"--max-retrains {args.max_retrains}: must be at least 1")
    if not args.retrain_seconds > 0:
        raise SearchError(f"--retrain-seconds {args.retrain_seconds}: must be positive")
    loopback = is_loopback(args.host)
    if args.no_token and not loopback:
        raise SearchError(f"--host {args.host} makes the studio reachable from other machines and requires the "
                          "token: drop --no-token")
    node_modules = find_node_modules()  # fail before loading anything if three.js is missing
    triggers = None
    if args.keyframes is not None:
        motion, triggers, start = _from_keyframes(args)
    else:
        motion = _motion.load_default_motion() if args.motion is None else _motion.load_motion(args.motion)
    save_to = Path(args.controllers) if args.controllers else Path(f"{motion.name}.controllers.json")
    start_from = save_to if save_to.is_file() else None
    from_demo = (start_from is None and args.controllers is None and args.motion is None
                 and DEMO_CONTROLLERS.is_file())
    if from_demo:
        start_from = DEMO_CONTROLLERS
    inputs = {"motion file": args.motion} if args.motion is not None and Path(args.motion).is_file() else {}
    if triggers is not None:  # the keyframe session saves beside the keyframes, never over the source controllers
        start_from = start
        save_to = Path(args.keyframes).with_suffix(".controllers.json")
        inputs.update({"keyframes file": args.keyframes, "controller file": args.controllers})
    app = create_app(motion, controllers=start_from, controllers_path=save_to, max_retrains=args.max_retrains,
                     triggers=triggers, retrain_seconds=args.retrain_seconds, node_modules=node_modules, inputs=inputs,
                     require_token=not args.no_token,
                     allowed_hosts=(set(LOOPBACK_HOSTS) | {args.host}) if loopback else None)
    token = app.state.token
    config = uvicorn.Config(app, host=args.host, port=args.port, log_level="warning")
    server = uvicorn.Server(config)

    # print the address once the socket is bound (port 0 means: whatever the OS chose)
    original_startup = server.startup

    async def startup(sockets=None):
        await original_startup(sockets=sockets)
        for s in server.servers:
            for sock in s.sockets:
                host, port = sock.getsockname()[:2]
                shown = "127.0.0.1" if host in ("0.0.0.0", "::") else (f"[{host}]" if ":" in host else host)
                fragment = f"#token={token}" if token else ""  # a fragment never reaches any server
                print(f"snnctl studio: {motion.name} at http://{shown}:{port}/{fragment}  (Ctrl+C to stop)", flush=True)
                if from_demo:
                    n = len(app.state.studio.entries())
                    print(f"snnctl studio: started from {DEMO_CONTROLLERS} (written by `make demo`): {n} controllers; "
                          f"Save writes {save_to}", flush=True)
                else:
                    print(f"snnctl studio: sessions are saved to {save_to}" + (" (loaded)" if start_from else ""),
                          flush=True)
                if not loopback:
                    print(f"snnctl studio: warning: listening on {args.host}, reachable from other machines; the "
                          "token in the address is required for every request", file=sys.stderr, flush=True)
                elif not token:
                    print("snnctl studio: warning: --no-token: any program on this machine can drive the studio",
                          file=sys.stderr, flush=True)
                return

    server.startup = startup  # type: ignore[method-assign]  # announce the address once the socket listens
    server.run()
    return 0


def _from_keyframes(args: argparse.Namespace) -> tuple:
    """The motion synthesised from ``--keyframes`` by ``--controllers``, its keyframes as triggers, the file."""
    from snnctl.errors import InputFileNotFoundError, SearchError
    from snnctl.search import load_controllers
    from snnctl.search.synthesize import read_keyframes, synthesize
    from snnctl.studio import _motion

    if args.controllers is None or not Path(args.controllers).is_file():
        raise SearchError("--keyframes needs --controllers FILE: the controllers that make the in-betweens")
    if not Path(args.keyframes).is_file():
        raise InputFileNotFoundError(f"{args.keyframes}: no such keyframe file")
    cs = load_controllers(args.controllers)
    skeleton = _motion.load_motion(args.motion if args.motion is not None else cs.motion)
    keys = read_keyframes(args.keyframes, units=args.units)
    motion, _ = synthesize(cs, keys, skeleton, name=Path(args.keyframes).stem)
    triggers = {}
    for d, (t, v) in keys.items():
        t, v = list(map(float, t)), list(map(float, v))
        if t[0] > 0:  # as the synthesis: from rest at 0 s
            t, v = [0.0] + t, [0.0] + v
        if t[-1] < motion.duration:
            t, v = t + [float(motion.duration)], v + [v[-1]]
        triggers[d] = (t, v)
    return motion, triggers, Path(args.controllers)
