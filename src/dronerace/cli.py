"""The ``dronerace`` command. Each subcommand parses its arguments here and calls one library function.

User errors (:class:`dronerace.errors.DroneraceError`) are printed as one line and exit with 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dronerace import __version__
from dronerace.errors import DroneraceError


def _cmd_fly(args: argparse.Namespace) -> None:
    if args.track is None:
        from dronerace.sim.manoeuvre import fly_manoeuvre, format_summary

        summary = fly_manoeuvre(duration_s=args.duration, plot_path=args.plot, device=args.device,
                                seed=args.seed)
        print(format_summary(summary))
    else:
        from dronerace.env.fly import fly_track

        print(fly_track(track=args.track, policy=args.policy, plot_path=args.plot,
                        device=args.device, seed=args.seed))


def _cmd_track_show(args: argparse.Namespace) -> None:
    from dronerace.world.plot import show_track

    if (args.file is None) == (args.level is None):
        raise DroneraceError("track show: give either a track FILE/name or --level N (not both)")
    out = show_track(file=args.file, level=args.level, seed=args.seed, out=args.out)
    print(f"wrote {out}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dronerace",
        description="Obstacle-aware drone racing: simulate, train and evaluate one racing policy.",
    )
    parser.add_argument("--version", action="version", version=f"dronerace {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    fly = sub.add_parser("fly", help="fly a scripted manoeuvre (or a track with a policy) and summarize it")
    fly.add_argument("--track", default=None,
                     help="a shipped track name or a track YAML file; without it, fly the built-in "
                          "take-off/hover/roll/yaw manoeuvre")
    fly.add_argument("--policy", default="scripted", help="policy for --track (default: scripted)")
    fly.add_argument("--duration", type=float, default=6.0, help="manoeuvre length in s (default 6)")
    fly.add_argument("--plot", type=Path, default=None, help="save a PNG plot of the flight here")
    fly.add_argument("--device", default="cpu", help="torch device (default cpu)")
    fly.add_argument("--seed", type=int, default=0)
    fly.set_defaults(func=_cmd_fly)

    track = sub.add_parser("track", help="inspect tracks")
    track_sub = track.add_subparsers(dest="track_command", metavar="ACTION")
    show = track_sub.add_parser("show", help="save a top and side view of a track as PNG")
    show.add_argument("file", nargs="?", default=None, help="a shipped track name or a track YAML file")
    show.add_argument("--level", type=int, default=None, help="draw a random track of difficulty level 1-4")
    show.add_argument("--seed", type=int, default=0, help="seed for --level (default 0)")
    show.add_argument("--out", type=Path, default=None, help="output PNG (default: <name>.png)")
    show.set_defaults(func=_cmd_track_show)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 0
    try:
        args.func(args)
    except DroneraceError as exc:
        print(f"dronerace: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dronerace: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
