"""``snnctl studio``: the interactive studio in the browser (§4.5, Figs. 10–11)."""

from __future__ import annotations

import sys

from snnctl.cli._common import command_help

__all__ = ["register", "run"]


def register(subparsers):
    p = subparsers.add_parser(
        "studio", help="open the interactive studio (3D reference and reconstruction, trigger editing, retraining)",
        **command_help(
            "Start a local web app to select joints, edit trigger points, retrain a DOF's controller and watch\n"
            "the reference and the reconstruction side by side in 3D. Open the address it prints.",
            "snnctl studio                                    # the bundled walk",
            "snnctl studio walk --controllers out/walk_controllers.json   # after `snnctl demo`",
            "snnctl studio clip.bvh --port 0                  # any free port"))
    p.add_argument("motion", nargs="?", default=None,
                   help="motion file (BVH, DeepMimic .txt/.json, ...) or a bundled clip name (default: walk)")
    p.add_argument("--controllers", metavar="FILE", default=None,
                   help="controller file to start from (if it exists) and to save to "
                        "(default: MOTION_NAME.controllers.json in the current folder)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default: 127.0.0.1, this machine only)")
    p.add_argument("--port", type=int, default=8765, help="port (default: 8765; 0 picks a free one)")
    p.add_argument("--max-retrains", type=int, default=2, metavar="N", help="retrains allowed at once (default: 2)")
    p.add_argument("--retrain-seconds", type=float, default=0.9, metavar="S",
                   help="time budget of a retrain: the search stops before a generation that would overrun it "
                        "and keeps the best controller so far (default: 0.9)")
    p.set_defaults(func=run)


def run(args):
    from pathlib import Path

    import uvicorn

    from snnctl.errors import SearchError
    from snnctl.studio import _motion
    from snnctl.studio.app import create_app, find_node_modules

    if not 0 <= args.port <= 65535:
        raise SearchError(f"--port {args.port}: must be between 0 and 65535")
    if args.max_retrains < 1:
        raise SearchError(f"--max-retrains {args.max_retrains}: must be at least 1")
    node_modules = find_node_modules()  # fail before loading anything if three.js is missing
    motion = _motion.load_default_motion() if args.motion is None else _motion.load_motion(args.motion)
    if not args.retrain_seconds > 0:
        raise SearchError(f"--retrain-seconds {args.retrain_seconds}: must be positive")
    save_to = Path(args.controllers) if args.controllers else Path(f"{motion.name}.controllers.json")
    start_from = save_to if save_to.is_file() else None
    app = create_app(motion, controllers=start_from, controllers_path=save_to, max_retrains=args.max_retrains,
                     retrain_seconds=args.retrain_seconds, node_modules=node_modules)
    config = uvicorn.Config(app, host=args.host, port=args.port, log_level="warning")
    server = uvicorn.Server(config)

    # print the address once the socket is bound (port 0 means: whatever the OS chose)
    original_startup = server.startup

    async def startup(sockets=None):
        await original_startup(sockets=sockets)
        for s in server.servers:
            for sock in s.sockets:
                host, port = sock.getsockname()[:2]
                shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
                print(f"snnctl studio: {motion.name} at http://{shown}:{port}/  (Ctrl+C to stop)", flush=True)
                print(f"snnctl studio: sessions are saved to {save_to}"
                      + (" (loaded)" if start_from else ""), flush=True)
                if args.host not in ("127.0.0.1", "localhost", "::1"):
                    print(f"snnctl studio: warning: listening on {args.host}, reachable from other machines",
                          file=sys.stderr, flush=True)
                return

    server.startup = startup
    server.run()
    return 0
