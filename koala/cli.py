"""The ``koala`` command: simulate, calibrate, check a serial link, drive a robot.

A thin layer on the public API. A fault in what the user gave (a koala error:
a behaviour spec, a serial link, an argument; a bprog error from a map; a file
that cannot be read or written) is one line on stderr and exit status 2,
never a traceback. Anything else is a bug in koala: one line asking for a bug
report, exit status 1, and the traceback only with ``koala --debug ...``.

    koala sim --steps 3000 --out log.csv         random exploration, 3 Prox phases
    koala calibrate --samples 50 --out cal.csv   supervised sensor-model placements
    koala protocol-check --port /dev/ttyUSB0     B, N, H and their parsed replies
    koala run --port /dev/ttyUSB0 --steps 600 --out run.csv          the random behaviour on a robot
    koala run obstacle_avoidance --sim --steps 3000                    a behaviour spec, simulated
    koala reproduce --out report/ [--seed S] [--quick]                 the whole paper, in simulation
    koala sweep --seeds 0-19 --out sweep/ [--quick] [--workers N | --scheduler tcp://HOST:PORT]   over seeds
    koala convert run.csv run.mcap [--arena NAME]                      a CSV log to MCAP, or back
    koala view run.mcap -o run.html                                    a replay page of a run
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import NoReturn

from bprog import BprogError, FilePolicy
from bprog.cli import Version, add_file_options, file_policy
from bprog.outputs import open_stream
from bprog.progress import Progress
from bprog.scale import add_executor_arguments, executor_from_args

from koala.calibration import record_placements
from koala.control import RealClock, run_loop
from koala.errors import BehaviourError, CommandLineError, KoalaError, LogError, ProtocolError
from koala.mcap_log import ExtraMissing
from koala.random_behaviour import RandomRotPolicy, explore
from koala.recording import CsvRecorder
from koala.recordings_cli import COMMANDS as RECORDING_COMMANDS, add_recording_commands, check_out, open_recorder
from koala.robot import KoalaRobot
from koala.sim import Arena, Simulator
from koala.sim.profile import DEFAULT_PROFILE, profile_named
from koala.transport import SerialTransport


USER_ERROR = 2
BUG = 1


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.exit(USER_ERROR, f"koala: {message}\n")


def _at_least(low: int):
    """An argparse type: an integer no smaller than ``low``, checked before any work."""

    def parse(text: str) -> int:
        value = int(text)
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
        return value

    parse.__name__ = "int"  # argparse names the type in its "invalid int value" message
    return parse


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value}")
    return value


_nonneg_int = _at_least(0)
_positive_int = _at_least(1)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="koala", description="The Koala robot: simulator, serial protocol, control loop.")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    parser.add_argument("--version", action=Version)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sim = sub.add_parser("sim", help="random-exploration run in the simulator, recorded to CSV")
    sim.add_argument("--steps", type=_nonneg_int, required=True, help="control steps (100 ms) per Prox phase; 3000 = 5 min")
    sim.add_argument("--out", required=True, help="the log to write: run.csv, or run.mcap (the robotics extra)")
    sim.add_argument("--seed", type=_nonneg_int, default=0)
    sim.add_argument("--prox", type=int, nargs="+", default=[0, 1, 2], choices=[0, 1, 2], help="phases to run")
    sim.add_argument("--translation", type=int, default=0, help="translation speed units (paper: 0)")
    sim.add_argument("--hold", type=_positive_int, default=10, help="steps each random Rot is held (paper: 10 = 1 s)")
    sim.add_argument("--ambient", action="store_true", help="also record the ambient-light sensors")
    _add_profile(sim)
    _add_quiet(sim)

    cal = sub.add_parser("calibrate", help="supervised sensor placements: readings per (Dir, Prox)")
    cal.add_argument("--samples", type=_positive_int, default=50)
    cal.add_argument("--out", required=True)
    cal.add_argument("--seed", type=_nonneg_int, default=0)

    check = sub.add_parser("protocol-check", help="send B, N, H to a serial Koala and print the replies")
    check.add_argument("--port", required=True)
    check.add_argument("--timeout", type=_positive_float, default=0.5, help="seconds per reply")

    run = sub.add_parser("run", help="run a behaviour spec (or the random behaviour) on a robot or in the simulator")
    run.add_argument("behaviour", nargs="?", default="random",
                     help="a behaviour spec file, the name of one koala ships (specs/koala/behaviours/), or "
                          "'random' (default)")
    where = run.add_mutually_exclusive_group(required=True)
    where.add_argument("--port", help="serial port of a real Koala")
    where.add_argument("--sim", action="store_true", help="run in the simulator, in the behaviour's arena")
    run.add_argument("--steps", type=_nonneg_int, required=True)
    run.add_argument("--map", default=None,
                     help="the learned map the behaviour asks (default: the learned counterpart of the behaviour's "
                          "own map that `make demo` writes, e.g. report/learned/light_map.yaml for phototaxis)")
    run.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                     help="a behaviour parameter, e.g. goal=-5 for turn_to_goal")
    run.add_argument("--out", help="the log to write: run.csv, or run.mcap (the robotics extra)")
    run.add_argument("--seed", type=_nonneg_int, default=0)
    run.add_argument("--translation", type=int, default=0, help="for the random behaviour")
    run.add_argument("--timeout", type=_positive_float, default=0.5)
    _add_profile(run, " (with --sim)")
    add_file_options(run, debug=False)

    rep = sub.add_parser("reproduce", help="reproduce the paper's experiment in the simulator, with a report")
    rep.add_argument("--out", required=True, help="folder for report.md, results.json, figures, data, learned maps")
    rep.add_argument("--seed", type=_nonneg_int, default=0)
    rep.add_argument("--quick", action="store_true", help="shorter phases (about a minute)")
    rep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    _add_profile(rep)
    _add_quiet(rep)

    swp = sub.add_parser("sweep", help="koala reproduce for many seeds, then the statistics across seeds")
    swp.add_argument("--seeds", required=True, help="e.g. 0-19, or 0,3,7")
    swp.add_argument("--out", required=True, help="folder for seed-S/ (one reproduce each), summary.md, summary.json")
    swp.add_argument("--quick", action="store_true", help="the quick variant of every seed's run")
    swp.add_argument("--dt", type=_positive_int, nargs="+", metavar="MS",
                     help="the dt values (ms) to learn and test, e.g. 100 300 900 (the main dt is always included)")
    swp.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    _add_profile(swp)
    _add_quiet(swp)
    add_executor_arguments(swp)
    add_recording_commands(sub)
    return parser


def _sim_profile(text: str) -> str:
    try:
        profile_named(text)
    except CommandLineError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _add_profile(parser: argparse.ArgumentParser, where: str = "") -> None:
    parser.add_argument("--sim-profile", type=_sim_profile, default=DEFAULT_PROFILE, metavar="PROFILE",
                        help=f"the simulated robot{where}: realistic (default) or ideal, or ideal+FACTOR "
                             "(docs/koala.md, Simulation profiles)")


def _add_quiet(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true",
                        help="no progress on stderr (shown only on a terminal anyway)")


def _progress(args: argparse.Namespace) -> bool | None:
    """The ``enabled`` of a :class:`bprog.progress.Progress`: off with ``--quiet``, else on a terminal only."""
    return False if args.quiet else None


class _Counting:
    """A recorder that advances a progress bar by one step per record it passes on."""

    def __init__(self, recorder, bar: Progress) -> None:
        self.recorder, self.bar = recorder, bar

    def write(self, record) -> None:
        self.recorder.write(record)
        self.bar.advance()


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return {
            "sim": _sim,
            "calibrate": _calibrate,
            "protocol-check": _protocol_check,
            "run": _run,
            "reproduce": _reproduce,
            "sweep": _sweep,
            **RECORDING_COMMANDS,
        }[args.command](args)
    except (KoalaError, BprogError, OSError) as exc:
        _say(args.command, _user_message(exc))
        return USER_ERROR
    except KeyboardInterrupt:
        _say(args.command, "interrupted")
        return 130
    except Exception as exc:
        if args.debug:
            raise
        _say(args.command, f"internal error, please report it as a bug (rerun with --debug for the traceback): "
                           f"{type(exc).__name__}: {exc}")
        return BUG


def _user_message(exc: BaseException) -> str:
    """A located spec error or a command-line mistake reads as it is; other faults say what kind they are."""
    if isinstance(exc, (BprogError, BehaviourError, CommandLineError, LogError, ExtraMissing)):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


def _say(command: str, message: str) -> None:
    """One line on stderr, whatever the message holds."""
    print(f"koala {command}: {' '.join(message.split())}", file=sys.stderr)


def _sim(args: argparse.Namespace) -> int:
    check_out(args.out)
    started = time.perf_counter()
    total = args.steps * len(args.prox)
    with open_recorder(args.out, Arena.single_wall()) as recorder, Progress("koala sim", total, unit="steps",
                                                     enabled=_progress(args)) as bar:
        rows = explore(
            args.steps,
            rng=args.seed,
            prox_values=args.prox,
            recorder=_Counting(recorder, bar),
            hold_steps=args.hold,
            translation=args.translation,
            ambient=args.ambient,
            profile=profile_named(args.sim_profile),
        )
    elapsed = time.perf_counter() - started
    simulated = rows * 0.1
    print(f"{rows} steps ({simulated:.0f} s simulated) in {elapsed:.2f} s -> {args.out}")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    sim = Simulator(Arena.single_wall(), rng=args.seed)
    data = record_placements(sim, samples=args.samples)
    with CsvRecorder(args.out, opener=open_stream) as recorder:
        for (direction, prox), readings in data.items():
            for k, row in enumerate(readings):
                recorder.write({"dir": direction, "prox": prox, "sample": k, **{f"px{i}": int(v) for i, v in enumerate(row)}})
    print(f"{len(data)} placements x {args.samples} readings -> {args.out}")
    return 0


def _protocol_check(args: argparse.Namespace) -> int:
    robot = KoalaRobot(SerialTransport(args.port), timeout=args.timeout)
    try:
        for letter in ("B", "N", "H"):
            try:
                reply = robot.query(letter)
            except ProtocolError as exc:
                print(f"koala protocol-check: {letter}: {type(exc).__name__}: {exc}", file=sys.stderr)
                return 1
            print(f"{letter}: {reply}")
    finally:
        robot.close()
    return 0


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    check_out(args.out)
    rng = np.random.default_rng(args.seed)
    params = _params(args.param)
    files = file_policy(args)  # --allow-path and --max, checked before any work
    behaviour = None if args.behaviour == "random" else _behaviour(args.behaviour, args.allow_path)
    from koala.behaviours.policy import BehaviourPolicy

    policy: RandomRotPolicy | BehaviourPolicy
    if behaviour is None:
        policy = RandomRotPolicy(rng, translation=args.translation)
    else:
        policy = BehaviourPolicy(behaviour, _learned_map(args.map or _default_map(behaviour), args.allow_path, files),
                                 rng, params)
    if args.sim:
        return _run_simulated(args, behaviour, policy, rng)
    robot = KoalaRobot(SerialTransport(args.port), timeout=args.timeout)
    try:  # the loop reads the ambient sensors too when the behaviour perceives light
        if args.out:
            with open_recorder(args.out, policy=policy) as recorder:
                result = run_loop(robot, policy, RealClock(), steps=args.steps, recorder=recorder)
        else:
            result = run_loop(robot, policy, RealClock(), steps=args.steps)
    finally:
        robot.close()
    print(f"{result.steps} steps, {result.overruns} overruns")
    return 0


def _behaviour(name: str, allow: Sequence[str] = ()):
    from pathlib import Path

    from koala.behaviours.spec import load_behaviour
    from koala.experiment.config import SPECS

    path = Path(name)
    if not path.exists() and not path.suffix:
        path = SPECS / "behaviours" / f"{name}.yaml"
        if not path.exists():
            names = sorted(p.stem for p in (SPECS / "behaviours").glob("*.yaml"))
            raise CommandLineError(f"no behaviour {name!r}; valid: random, {', '.join(names)}, or a spec file")
    return load_behaviour(path, tuple(allow))


def _default_map(behaviour) -> str:
    """Where `make demo` writes the learned version of the map this behaviour names (same file name)."""
    return f"report/learned/{behaviour.map_path.name}"


def _learned_map(path: str, allow: Sequence[str] = (), files: FilePolicy | None = None):
    from pathlib import Path

    import bprog

    if not Path(path).exists():
        raise CommandLineError(f"no learned map at {path}: run `koala reproduce --out report/` (or `make demo`) "
                               "first, or give --map")
    return bprog.load(path, allow_paths=allow, limits=files.limits if files is not None else None)


def _params(items: list[str]) -> dict[str, int]:
    params = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            params[name] = int(value)
        except ValueError:
            raise CommandLineError(f"--param {item!r}: expected NAME=INTEGER") from None
        if not sep or not name:
            raise CommandLineError(f"--param {item!r}: expected NAME=INTEGER")
    return params


def _run_simulated(args: argparse.Namespace, behaviour, policy, rng) -> int:
    from koala.experiment.trials import arena_named, default_start, run_policy

    profile = profile_named(args.sim_profile)
    sim = profile.simulator(arena_named(behaviour.arena if behaviour else "single_wall"), rng=rng.spawn(1)[0])
    if behaviour is None or behaviour.arena == "single_wall":
        sim.place_at_location(0, 1)
    else:
        default_start(sim, rng)
    recorder = open_recorder(args.out, sim.arena, policy) if args.out else None
    try:
        run_policy(sim, policy, args.steps, recorder)
    finally:
        if recorder is not None:
            recorder.close()
    minutes = args.steps * 0.1 / 60
    print(f"{args.steps} steps ({minutes:.1f} simulated min), {sim.collisions} collisions"
          + (f", ball moved to ({sim.ball[0]:.2f}, {sim.ball[1]:.2f})" if sim.ball else "")
          + (f" -> {args.out}" if args.out else ""))
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from pathlib import Path

    from koala.experiment.config import ExperimentConfig, quick
    from koala.experiment.reproduce import reproduce

    config = ExperimentConfig(seed=args.seed, figures=not args.no_figures, sim_profile=args.sim_profile)
    if args.quick:
        config = quick(config)
    out = Path(args.out)
    results = reproduce(config, out, progress=_progress(args))
    main_dt = str(config.main_dt_ms)
    print(f"turn to goal at {main_dt} ms: {results.turn_to_goal[main_dt].success:.0%} "
          f"(circular Dir: {results.turn_to_goal_circular[main_dt].success:.0%}); "
          f"localisation {results.localisation.accuracy:.0%}; {results.seconds:.0f} s")
    print(f"report: {out / 'report.md'}")
    return 0



def _sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from koala.experiment.config import ExperimentConfig, quick
    from koala.experiment.sweep import parse_seeds, sweep

    seeds = parse_seeds(args.seeds)
    config = ExperimentConfig(figures=not args.no_figures, sim_profile=args.sim_profile)
    config = quick(config) if args.quick else config
    if args.dt:
        config = replace(config, dts_ms=tuple(sorted(set(args.dt) | {config.main_dt_ms})))
    out = Path(args.out)
    with executor_from_args(args) as where:
        summary = sweep(config, seeds, out, where, progress=_progress(args))
    main_dt = config.main_dt_ms
    rate = summary["measurements"][f"turn_to_goal.{main_dt}.success"]
    interval = "" if rate["ci95"] is None else f" (95% interval {rate['ci95'][0]:.0%}–{rate['ci95'][1]:.0%})"
    print(f"{len(seeds)} seeds: turn to goal at {main_dt} ms {rate['mean']:.0%} on average{interval}")
    print(f"summary: {out / 'summary.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
