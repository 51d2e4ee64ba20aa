"""Entry point of the ``reachpark`` command.

Start-up stays light: ``import reachpark`` imports nothing numeric (PEP 562 lazy
names), the command modules only describe their arguments at import time and import
their implementation (numba kernels, CasADi, OSQP, matplotlib) inside the handlers, and
``reachpark scenarios`` lists the built-in scenario files without loading any of them.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import sys
import tomllib
from collections.abc import Callable, Sequence
from importlib import resources

from reachpark import __version__, notices
from reachpark.cli._common import check_outputs_not_inputs
from reachpark.errors import ConfigError, ReachparkError
from reachpark.plugins import load_plugins

__all__ = ["build_parser", "builtin_scenario_descriptions", "main"]

#: Commands that run numba kernels in this process (a notice before the first compile).
_NUMERIC_COMMANDS = frozenset({"reachable-set", "rollout", "plan", "simulate", "reproduce"})

#: Modules that add subcommands: each has ``register(subparsers)``.
_COMMAND_MODULES = ("reachpark.cli.commands",)


#: What argparse takes for a negative number rather than an option: ``-1``, ``-.5``,
#: and also the comma lists ``-1,2,40`` (poses) and ``-1e3`` (its own pattern only
#: knows ``-1`` and ``-1.5``), so ``--start -1,2,40`` reads a value.
_NEGATIVE_VALUE = re.compile(r"^-\.?\d[\d.,eE+\-]*$")


def _negative_values(parser: argparse.ArgumentParser) -> None:
    """Let ``parser`` and its subcommands read ``-1,2,40`` as a value (none of them has
    an option that looks like a number)."""
    parser._negative_number_matcher = _NEGATIVE_VALUE
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _negative_values(sub)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="reachpark",
        description="Reachable-set based planning and tracking for automated vertical parking.",
    )
    parser.add_argument("--version", action="version", version=f"reachpark {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)"
    )
    parser.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no notices of what takes time and no progress bars (also accepted after "
        "the subcommand)",
    )
    parser.add_argument(
        "--plugin",
        action="append",
        metavar="MODULE|FILE.py",
        help="import a module or file that registers a controller, estimator, disturbance "
        "profile or planner of one's own before anything else (repeatable; also accepted "
        "after the subcommand; see reachpark.plugins)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        mod.register(sub)
    _light_scenarios_listing(sub)
    _negative_values(parser)
    return parser


#: Order of the paper's six scenarios in listings (others follow by name).
_PAPER_ORDER = ("7m-free", "7m-top", "7m-bottom", "6m-free", "6m-top", "6m-bottom")


def builtin_scenario_descriptions() -> dict[str, str]:
    """``name -> description`` of the built-in scenarios, read from their TOML files
    (no scenario is built, so nothing numeric is imported).

    Examples
    --------
    >>> list(builtin_scenario_descriptions())[:3]
    ['7m-free', '7m-top', '7m-bottom']
    """
    files = resources.files("reachpark").joinpath("scenarios")
    found = {}
    for f in files.iterdir():
        if f.name.endswith(".toml"):
            data = tomllib.loads(f.read_text(encoding="utf-8"))
            found[f.name[:-5]] = str(data.get("description", ""))
    names = [n for n in _PAPER_ORDER if n in found]
    names += sorted(n for n in found if n not in _PAPER_ORDER)
    return {n: found[n] for n in names}


def _light_scenarios_listing(sub: argparse._SubParsersAction) -> None:
    """``reachpark scenarios`` (without ``--json``) from the TOML files alone."""
    parser = sub.choices.get("scenarios")
    full: Callable[[argparse.Namespace], int] | None = (
        parser.get_default("func") if parser is not None else None
    )
    if full is None:
        return

    def listing(args: argparse.Namespace) -> int:
        if getattr(args, "json", False):
            return full(args)
        for name, description in builtin_scenario_descriptions().items():
            print(f"{name:10s} {description}")
        return 0

    parser.set_defaults(func=listing)


def _check_environment() -> None:
    """Settings of the environment that would fail deep inside a library: refused in
    one line before anything imports it. Output that the terminal's encoding cannot
    show (a non-UTF-8 locale) is written with replacement characters, never a
    traceback."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="replace")
    threads = os.environ.get("NUMBA_NUM_THREADS")
    if threads is not None and threads.strip():
        try:
            ok = int(threads) >= 1
        except ValueError:
            ok = False
        if not ok:
            raise ConfigError(
                f"NUMBA_NUM_THREADS = {threads!r}: expected an integer >= 1 (or unset it)"
            )


def _take_plugins(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """``argv`` without its ``--plugin X`` / ``--plugin=X`` options, and the X's (taken
    out before parsing, so that the plugins' names are valid choices of every option).

    Examples
    --------
    >>> _take_plugins(["simulate", "a", "--plugin", "m.py", "--plugin=n"])
    (['simulate', 'a'], ['m.py', 'n'])

    ``--quiet`` after the subcommand moves before it (it is a global option):

    >>> _take_plugins(["plan", "7m-top", "--quiet"])
    (['--quiet', 'plan', '7m-top'], [])
    """
    rest: list[str] = []
    found: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg == "--":
            rest += [arg, *it]
        elif arg == "--plugin":
            found.append(next(it, ""))
        elif arg.startswith("--plugin="):
            found.append(arg.split("=", 1)[1])
        elif arg == "--quiet" and rest:  # after the subcommand: as the global option
            rest.insert(0, arg)
        else:
            rest.append(arg)
    return rest, found


def _not_interrupted(record: logging.LogRecord) -> bool:
    """False for a log record about an exception raised while a Ctrl-C was being
    handled (e.g. SQLAlchemy's "Error closing cursor" when the interrupt lands in an
    Optuna storage query): the command reports the interrupt once, on one line, never
    as another library's traceback."""
    exc = record.exc_info[1] if record.exc_info else None
    seen = 0
    while exc is not None and seen < 32:
        if isinstance(exc, KeyboardInterrupt):
            return False
        exc, seen = exc.__context__, seen + 1
    return True


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 failed result, 2 bad input)."""
    try:
        _check_environment()
    except ReachparkError as exc:
        print(f"reachpark: error: {exc}", file=sys.stderr)
        return 2
    argv, specs = _take_plugins(sys.argv[1:] if argv is None else argv)
    try:
        plugins = load_plugins(specs)
    except ReachparkError as exc:
        print(f"reachpark: error: --plugin: {exc}", file=sys.stderr)
        return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    args.plugins = plugins
    logging.basicConfig(
        level=[logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)],
        format="%(levelname)s %(name)s: %(message)s",
    )
    for h in logging.getLogger().handlers:
        h.addFilter(_not_interrupted)  # once: addFilter keeps one of each
    handler = None
    if not args.quiet:
        handler = notices.enable(sys.stderr, compile_notice=args.command in _NUMERIC_COMMANDS)
    try:
        return _run(parser, args)
    finally:
        if handler is not None:
            notices.disable(handler)


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """Run the parsed command; exit codes as :func:`main`."""
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        check_outputs_not_inputs(args)
        return int(args.func(args) or 0)
    except ReachparkError as exc:
        print(f"reachpark {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"reachpark {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(
            f"reachpark {args.command}: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(
                ": "
            ),
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
