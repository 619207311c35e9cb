"""The ``geardyn`` command line: parse, call the library, print.

This module only builds the parser and dispatches; each command lives in its own module
(``geardyn.cli.stiffness``, ...), and what they share in ``geardyn.cli._common``. Every error a
user can cause ends with one ``geardyn: error: ...`` line on stderr and exit code 2, never a
traceback. ``docs/cli.md`` is the reference.
"""

from __future__ import annotations

import sys
import warnings

from geardyn.cli import analyze, cases, contact, faults, fe_check, frf, modes, reproduce, simulate, stiffness, sweep
from geardyn.cli._common import EXIT_USAGE, Parser
from geardyn.errors import GeardynError

__all__ = ["FLAGS", "build_parser", "main"]

#: Library parameter (as named by :attr:`GeardynError.parameter`) -> the flag that sets it.
FLAGS = {
    "RootCrack.level": "--crack",
    "ToothFault.tooth": "--tooth",
    "ToothFault.halves": "--half",
    "ToothFault.member": "--faulty-gear",
    "duration": "--duration",
    "transient": "--transient",
    "sample_rate": "--sample-rate",
    "rtol": "--rtol",
    "modes_below": "--modes-below",
    "stage": "--stage",
    "positions": "--positions",
    "mesh_size": "--mesh-size",
    "crack_level": "--crack",
    "slices": "--slices",
    "hertz": "--hertz",
    "resume": "--resume",
    "method": "--integrator",
    "speed_window": "--speed-window",
    "read_signal.sample_rate": "--fs",
    "speeds_rpm": "--speeds",
    "harmonics": "--harmonics",
    "pitch_deviation": "--fpb-um",
    "profile_deviation": "--ffa-um",
    "torques": "--torques",
    "tip_relief": "--tip-relief-um",
    "ContactOptions.slices": "--slices",
    "ContactOptions.positions": "--positions",
    "ContactOptions.coupling_length": "--coupling-length-mm",
}

COMMANDS = (stiffness, faults, contact, simulate, modes, frf, analyze, fe_check, reproduce, sweep, cases)


def build_parser() -> Parser:
    """The argument parser of every subcommand."""
    from geardyn import __version__

    parser = Parser(prog="geardyn", description="Fault-aware gear dynamics: mesh stiffness, faults, dynamics.")
    parser.add_argument("--version", action="version", version=f"geardyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"geardyn: warning: {message}", file=sys.stderr)


def _message(err: GeardynError) -> str:
    flag = FLAGS.get(getattr(err, "parameter", None) or "")
    return f"{flag}: {err}" if flag else str(err)


def main(argv=None) -> int:
    """Entry point of the ``geardyn`` console script; returns the exit code.

    The only place that changes global state: the non-interactive matplotlib backend, and warnings
    printed once per run as one ``geardyn: warning:`` line each.
    """
    import matplotlib

    matplotlib.use("Agg")
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("once")
            warnings.showwarning = _show_warning
            return args.func(args)
    except GeardynError as err:
        print(f"geardyn: error: {_message(err)}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        return 0


