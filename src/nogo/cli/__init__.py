"""The ``nogo`` command line: a thin layer over the library (``python -m nogo`` is the same).

Each subcommand module (plan, train, evaluate, map, simulate, reproduce) adds its parsers and imports only
downward, from :mod:`nogo.cli.common` and the library. Bad input: one line on stderr, exit code 2; Ctrl-C or SIGTERM:
what was done is kept, exit code 130; any other failure: one line, exit code 1.
"""

from __future__ import annotations

import functools
import signal
import sys
import threading
import warnings
from collections.abc import Sequence

from nogo.cli import evaluate as evaluate_cli
from nogo.cli import map as map_cli
from nogo.cli import plan as plan_cli
from nogo.cli import reproduce as reproduce_cli
from nogo.cli import simulate as simulate_cli
from nogo.cli import train as train_cli
from nogo.cli.common import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED, Parser
from nogo.errors import NogoError
from nogo.processes import exit_soon_after_interrupt
from nogo.version import __version__


def build_parser() -> Parser:
    parser = Parser(prog="nogo", description="Plan paths around circular no-go zones; compare RL and optimal "
                                             "control.")
    parser.add_argument("--version", action="version", version=f"nogo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    for module in (plan_cli, train_cli, evaluate_cli, map_cli, simulate_cli, reproduce_cli):
        module.add_commands(sub)
    return parser


@functools.lru_cache(maxsize=1)
def _parser() -> Parser:
    """The parser, built once a process (``main`` called again, as the tests do, reuses it)."""
    return build_parser()


EXIT_DEADLINE_SECONDS = 4.0
"""After Ctrl-C or SIGTERM a command stops within this (what it had done kept), even from inside compiled code
or a solver."""


def _terminate(signum, frame):
    raise KeyboardInterrupt  # SIGTERM stops like Ctrl-C: the work done so far is kept


def _warning(message, category, filename, lineno, line=None) -> str:
    return f"nogo: warning: {message}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``nogo`` command."""
    warnings.formatwarning = _warning  # the library's warnings as one line, like its errors
    args = _parser().parse_args(argv)
    previous = signal.signal(signal.SIGTERM, _terminate) if _main_thread() else None
    try:
        with exit_soon_after_interrupt(EXIT_DEADLINE_SECONDS, EXIT_INTERRUPTED, "nogo: interrupted\n"):
            return args.run(args)
    except NogoError as exc:
        print(f"nogo: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("nogo: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader (e.g. head) went away: nothing left to say
        return 0
    except (OSError, MemoryError, RuntimeError) as exc:
        print(f"nogo: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
