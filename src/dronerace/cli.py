"""The ``dronerace`` command. Each subcommand parses its arguments here and calls one function of
the command layer (:mod:`dronerace.app`) or the library.

User errors (:class:`dronerace.errors.DroneraceError`, and an ``OSError`` of a path the system
refuses, e.g. a name over the file system's limit, 255 bytes on most) are printed as one line and
exit with 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path

from dronerace import __version__
from dronerace.cfg import MAX_SEED, clip, shipped_presets, show
from dronerace.errors import DroneraceError
from dronerace.learn.shipped import shipped_names

SHIPPED_HELP = (f"{', '.join(shipped_names())} (checkpoints in the package: the shipped policy, "
                "then the stages of its training chain and the previous release's stages 2-3)")
"""How the help of every option that takes a policy checkpoint names the shipped ones."""


def _threads(args: argparse.Namespace) -> None:
    """torch's CPU threads for a command that steps the env (``--threads``, default 1): two OpenMP
    threads spin-wait and collapse beside another busy process (docs/learning.md, *Threads beside a
    busy machine*), and the env's small ops gain little from a second one on an idle machine."""
    import torch

    torch.set_num_threads(args.threads)


def _cmd_fly(args: argparse.Namespace) -> None:
    _threads(args)
    if args.track is None and (args.policy != "scripted" or args.without_obstacles):
        raise DroneraceError("fly: --policy and --without-obstacles fly a --track; without one, fly flies "
                             "the built-in manoeuvre, which has neither")
    if args.track is None:
        from dronerace.app.manoeuvre import fly_manoeuvre, format_summary

        summary = fly_manoeuvre(duration_s=args.duration, plot_path=args.plot, device=args.device,
                                seed=args.seed)
        print(format_summary(summary))
    else:
        from dronerace.app.fly import fly_track

        act, base = None, None
        if args.policy != "scripted":
            from dronerace.evaluate.policies import checkpoint_env_cfg, resolve_policy

            base = checkpoint_env_cfg(args.policy)
            if base is None:
                raise DroneraceError(f"--policy {clip(args.policy)}: fly needs a shipped name "
                                     f"({', '.join(shipped_names())}), a dronerace training checkpoint "
                                     "(its env config sets the camera) or 'scripted'")
            act = resolve_policy(args.policy, None, args.device)
        print(fly_track(track=args.track, policy=args.policy, plot_path=args.plot,
                        device=args.device, seed=args.seed, act=act, base=base,
                        obstacles=not args.without_obstacles))


def _cmd_track_show(args: argparse.Namespace) -> None:
    from dronerace.app.track import show_track

    if (args.file is None) == (args.level is None):
        raise DroneraceError("track show: give either a track FILE/name or --level N (not both)")
    out = show_track(file=args.file, level=args.level, seed=args.seed, out=args.out)
    print(f"wrote {out}")


def _cmd_train(args: argparse.Namespace) -> None:
    from dronerace.app.train import train_policy

    run_dir = train_policy(config=args.config, overrides=args.overrides, resume=args.resume,
                           run_dir=args.run_dir, device=args.device, seed=args.seed)
    print(f"run directory: {run_dir}")


PRETRAIN_FLAGS = ("profile", "num_images", "epochs", "beta", "seed")
"""``pretrain-encoder`` flags that set the PretrainCfg field of the same name."""


def _cmd_pretrain(args: argparse.Namespace) -> None:
    from dronerace.app.pretrain import pretrain
    from dronerace.learn.config import load_pretrain_cfg

    flags = {name: getattr(args, name) for name in PRETRAIN_FLAGS if getattr(args, name) is not None}
    cfg = load_pretrain_cfg(args.config, args.overrides, flags)
    print(f"encoder weights: {pretrain(cfg, out_dir=args.out, device=args.device)}")


def _cmd_export(args: argparse.Namespace) -> None:
    from dronerace.app.export import export_policy

    graph, contract = export_policy(args.policy, args.onnx)
    print(f"onnx: {graph}\ncontract: {contract}")


def _cmd_interpolate(args: argparse.Namespace) -> None:
    from dronerace.app.interpolate import interpolate_policy

    print(f"wrote {interpolate_policy(args.start, args.tuned, args.alpha, args.out)}")


def _cmd_eval(args: argparse.Namespace) -> None:
    _threads(args)
    from dronerace.app.evaluate import evaluate

    run_dir = evaluate(suite=args.suite, policy=args.policy, out_dir=args.out, quick=args.quick,
                       device=args.device, seed=args.seed, episodes=args.episodes,
                       tracks_per_level=args.tracks_per_level, level=args.level, track=args.track,
                       preset=args.preset, overrides=args.overrides, record=args.record,
                       without_obstacles=args.without_obstacles, ablate=args.ablate, mirror=args.mirror,
                       jobs=args.jobs)
    print(f"report: {run_dir / 'report.html'}")


def _cmd_replay(args: argparse.Namespace) -> None:
    if args.list:
        from dronerace.app.replay import format_listing

        print(format_listing(args.run_dir))
        return
    if args.video is not None:
        from dronerace.app.replay import check_page_path, export_video

        if args.out is not None:
            check_page_path(args.out)  # before the video is written
        print(f"wrote {export_video(args.run_dir, args.episode, args.video)}")
        if args.out is None:
            return
    from dronerace.app.replay import export_replay

    print(f"wrote {export_replay(args.run_dir, args.episode, args.out)}")


def _int_in(lo: int | None, hi: int | None) -> Callable[[str], int]:
    """argparse type: an integer in [lo, hi] (no bound for None); the text is quoted cut."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:  # also one of more than 4300 digits
            raise argparse.ArgumentTypeError(f"not an integer: {show(text, 60)}") from None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            top = "2^62" if hi == MAX_SEED else hi
            raise argparse.ArgumentTypeError(f"{show(value, 60)} is below {lo}" if hi is None
                                             else f"{show(value, 60)} is out of range [{lo}, {top}]")
        return value
    return parse


def _number(text: str) -> float:
    """argparse type: any float, ``nan`` and ``inf`` too (the command checks its range), not argparse's
    ``float``, whose error quotes the whole text."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {show(text, 60)}") from None


_seed = _int_in(0, MAX_SEED)
_count = _int_in(0, None)
_integer = _int_in(None, None)
"""Any integer (the command checks its range), not argparse's ``int``, whose error quotes the whole text."""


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
    fly.add_argument("--policy", default="scripted",
                     help=f"policy for --track: scripted, {SHIPPED_HELP} or a training checkpoint .pt "
                          "(default: scripted)")
    fly.add_argument("--duration", type=float, default=6.0, help="manoeuvre length in s (default 6)")
    fly.add_argument("--plot", type=Path, default=None,
                     help="save a PNG plot of the flight here (a .png file; another suffix is refused)")
    fly.add_argument("--device", default="cpu", help="torch device (default cpu)")
    fly.add_argument("--seed", type=_seed, default=0)
    fly.add_argument("--without-obstacles", action="store_true",
                     help="fly --track with its gates only, the track file's obstacles left out")
    fly.add_argument("--threads", type=_int_in(1, 1024), default=1,
                     help="torch CPU threads (default 1: a second spin-waits beside any other busy process)")
    fly.set_defaults(func=_cmd_fly)

    track = sub.add_parser("track", help="inspect tracks")
    track.set_defaults(func=lambda _args: track.print_help())
    track_sub = track.add_subparsers(dest="track_command", metavar="ACTION")
    show = track_sub.add_parser("show", help="save a top and side view of a track as PNG")
    show.add_argument("file", nargs="?", default=None, help="a shipped track name or a track YAML file")
    show.add_argument("--level", type=_integer, default=None, help="draw a random track of difficulty level 1-4")
    show.add_argument("--seed", type=_seed, default=0, help="seed for --level (default 0)")
    show.add_argument("--out", type=Path, default=None,
                      help="output .png file, or a folder for <name>.png (default: ./<name>.png; another suffix is "
                           "refused, nothing written)")
    show.set_defaults(func=_cmd_track_show)

    train = sub.add_parser("train", help="train a racing policy with PPO (new random tracks every rollout)")
    train.add_argument("--config", default=None,
                       help=f"training preset ({', '.join(shipped_presets('train'))}) or a YAML file (default "
                            "cpu; not with --resume, which keeps the run's config)")
    train.add_argument("overrides", nargs="*", metavar="key.sub=value", help="config overrides")
    train.add_argument("--resume", type=Path, default=None, metavar="RUN_DIR", help="continue a run")
    train.add_argument("--run-dir", type=Path, default=None,
                       help="run directory of a new run (default runs/<config>-<time>; not with --resume)")
    train.add_argument("--device", default="cpu")
    train.add_argument("--seed", type=_seed, default=None, help="override the preset's seed")
    train.set_defaults(func=_cmd_train)

    pre = sub.add_parser("pretrain-encoder", help="pretrain the depth (collision) encoder on random scenes")
    pre.add_argument("--config", default=None,
                     help=f"pretrain preset ({', '.join(shipped_presets('pretrain'))}) or a YAML file "
                          "(default: the PretrainCfg defaults)")
    pre.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides, e.g. robot_radius=0.25")
    pre.add_argument("--out", type=Path, default=Path("runs/encoder"), help="output directory")
    pre.add_argument("--device", default="cpu")
    pre.add_argument("--profile", default=None, help="= profile=NAME: env preset of camera and drone box")
    pre.add_argument("--num-images", type=_integer, default=None, help="= num_images=N")
    pre.add_argument("--epochs", type=_integer, default=None, help="= epochs=N")
    pre.add_argument("--beta", type=float, default=None, help="= beta=X, the KL weight")
    pre.add_argument("--seed", type=_seed, default=None, help="= seed=N")
    pre.set_defaults(func=_cmd_pretrain)

    exp = sub.add_parser("export", help="write a policy checkpoint as ONNX, with its input/output contract")
    exp.add_argument("policy", help=f"a training checkpoint (.pt), or {SHIPPED_HELP}")
    exp.add_argument("--onnx", type=Path, required=True,
                     help="output .onnx file (another suffix is refused); the contract goes beside it (.json)")
    exp.set_defaults(func=_cmd_export)

    mix = sub.add_parser("interpolate", help="a policy between two checkpoints of one lineage (weight interpolation)")
    mix.add_argument("start", metavar="START",
                     help=f"the checkpoint TUNED's run was warm-started from: a training checkpoint (.pt), or "
                          f"{SHIPPED_HELP}")
    mix.add_argument("tuned", metavar="TUNED",
                     help="the fine-tuned checkpoint (the same kinds as START), same layers and inputs; the output "
                          "keeps its config, observation sizes, critic and optimizer")
    mix.add_argument("--alpha", type=_number, required=True,
                     help="weight of TUNED, in [0, 1]: each actor tensor is (1 - alpha) * START + alpha * TUNED")
    mix.add_argument("--out", type=Path, required=True,
                     help="output checkpoint, a .pt file (another suffix is refused; never START or TUNED)")
    mix.set_defaults(func=_cmd_interpolate)

    ev = sub.add_parser("eval", help="run the paper's evaluation suites and write a report")
    ev.add_argument("--suite", default="all", help="levels, tracks, hard, structured or all (default all)")
    ev.add_argument("--policy", default=None,
                    help=f"{SHIPPED_HELP}, scripted, a checkpoint or TorchScript .pt, or module:function "
                         "(default: shipped)")
    ev.add_argument("--quick", action="store_true", help="fewer tracks and episodes (minutes on a CPU)")
    ev.add_argument("--out", type=Path, default=None,
                    help="run directory (default runs/eval-<suite>[-quick]-<policy>-seed<seed>)")
    ev.add_argument("--preset", default=None,
                    help="env preset (default: a checkpoint's own env config, else state)")
    ev.add_argument("overrides", nargs="*", metavar="key.sub=value", help="env config overrides")
    ev.add_argument("--track", default=None, help="evaluate one track file or shipped track name")
    ev.add_argument("--level", type=_integer, default=None, help="evaluate random tracks of one level (1-4)")
    ev.add_argument("--without-obstacles", action="store_true",
                    help="fly --suite hard or structured, or --track, with gates only, the track files' "
                         "obstacles left out")
    ev.add_argument("--ablate", action="store_true",
                    help="fly --track with gates only, with each of its obstacles alone (file order, from 0) "
                         "and with all: which obstacle fails the policy")
    ev.add_argument("--mirror", action="store_true",
                    help="fly the named tracks' mirror images (y -> -y; --suite tracks, hard or structured, or "
                         "--track): does the policy fly a left turn as it flies a right one?")
    ev.add_argument("--episodes", type=_integer, default=None, help="episodes per track")
    ev.add_argument("--tracks-per-level", type=_integer, default=None, help="random tracks per level")
    ev.add_argument("--device", default="cpu")
    ev.add_argument("--seed", type=_seed, default=0)
    ev.add_argument("--record", type=_count, default=0, metavar="N",
                    help="keep N episodes per case for `dronerace replay` (RUN/replays/; default 0)")
    ev.add_argument("--threads", type=_int_in(1, 1024), default=1,
                    help="torch CPU threads (default 1: a second spin-waits beside any other busy process)")
    ev.add_argument("--jobs", type=_int_in(1, 1024), default=1,
                    help="worker processes flying the cases in parallel, each with --threads (default 1; "
                         "2 on 2 cores halves a full suite; the results do not change)")
    ev.set_defaults(func=_cmd_eval)

    rp = sub.add_parser("replay", help="write a recorded episode (eval --record) as a self-contained HTML viewer")
    rp.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="an eval run directory made with --record")
    rp.add_argument("--episode", default=None, metavar="ID", help="episode id (default: the first one of --list)")
    rp.add_argument("--out", type=Path, default=None,
                    help="output .html file (default RUN_DIR/replays/<ID>.html; another suffix is refused)")
    rp.add_argument("--list", action="store_true", help="list the recorded episodes: id, case, outcome")
    rp.add_argument("--video", type=Path, default=None, metavar="FILE",
                    help="write a chase-view video beside the depth frames instead of the HTML: a .mp4 (needs "
                         "the 'video' extra) or .gif file, another suffix is refused; with --out too, both")
    rp.set_defaults(func=_cmd_replay)
    return parser


def _interrupt_once(signum: int, frame: object) -> None:
    """The command's SIGINT handler: the first Ctrl-C raises KeyboardInterrupt, the ones after it are
    ignored (a second Ctrl-C while the first unwound, or while "interrupted" was printed, escaped as
    a traceback). ``dronerace train`` holds its own handler while it trains (it saves first) and gives
    this one back as its interrupt unwinds: a Ctrl-C that comes while a KeyboardInterrupt is already
    being handled is the same request, and is ignored too (raised, it escaped main's own handling of
    the first one: the fuzzer, 1 of 2,000 cases)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if isinstance(sys.exc_info()[1], KeyboardInterrupt):
        return
    raise KeyboardInterrupt


def _os_error_line(exc: OSError) -> str:
    """An OSError as the commands word their own errors, ``<path>: File name too long`` (the path
    cut), not Python's ``[Errno 36] File name too long: '<path>'``; without a path, its text cut."""
    if exc.filename is None or not exc.strerror:
        return clip(str(exc), 400)
    paths = " -> ".join(clip(str(name)) for name in (exc.filename, exc.filename2) if name is not None)
    return f"{paths}: {exc.strerror}"


def main(argv: list[str] | None = None, *, keep_sigint: bool = False) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); the exit status: 0, 2 (an error, its
    message on stderr), 130 (interrupted). While it runs, Ctrl-C takes :func:`_interrupt_once`
    (when the caller's handler is Python's default); the caller's handler is given back as its last
    act, so that a Ctrl-C from then on is the caller's. ``keep_sigint`` (the console script, whose
    process ends next): Ctrl-C stays ignored instead, so that a third one in quick succession ends in
    the exit status and not in a KeyboardInterrupt traceback."""
    ours = threading.current_thread() is threading.main_thread() and \
        signal.getsignal(signal.SIGINT) is signal.default_int_handler
    previous = signal.signal(signal.SIGINT, _interrupt_once) if ours else None
    try:
        return _run(argv, ours)
    finally:
        if ours:
            _give_back(signal.SIG_IGN if keep_sigint else previous)


def _run(argv: list[str] | None, ours: bool) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not hasattr(args, "func"):
            parser.print_help()
            return 0
        args.func(args)
    except DroneraceError as exc:
        print(f"dronerace: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path the user gave that the system refuses (too long, no permission, ...)
        print(f"dronerace: error: {_os_error_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if ours:  # also when a command raised it itself, or train's handler did
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        print("dronerace: interrupted", file=sys.stderr)
        return 130
    return 0


def _give_back(handler: object) -> None:
    """SIGINT to ``handler`` (the caller's): :func:`main`'s last act. A Ctrl-C that lands during or
    after this call is the caller's, raised by its own handler (the fuzzer's oracle, which calls
    :func:`main` in-process, tells it from one that escaped the command by this frame)."""
    signal.signal(signal.SIGINT, handler)


def console() -> None:
    """The ``dronerace`` console script: :func:`main` with ``keep_sigint``, then exit with its status."""
    sys.exit(main(keep_sigint=True))


if __name__ == "__main__":
    console()
