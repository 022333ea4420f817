"""What the subcommands share: the parser whose usage errors are one line, scenario flags, flags made from
config dataclasses (every documented field reachable, its docstring as help), output-path checks.

Exit codes: 0 done, 1 a failure that is not the input's fault, 2 bad input, 130 interrupted (Ctrl-C, SIGTERM).
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import itertools
import sys
import textwrap
import typing
from collections.abc import Iterable
from functools import cache
from pathlib import Path
from typing import Any, Literal, Union

from nogo.errors import NogoError
from nogo.maps.runner import GOAL_HEADING
from nogo.planners.base import ALIASES, METHODS, canonical
from nogo.scenario import AUTO_HEADING, Scenario, builtin_names, builtin_scenario, load_scenario

EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".svgz", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")
"""Image formats matplotlib writes without extra packages."""


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (and exit code 2)."""

    def error(self, message: str):
        print(f"nogo: error: {message} (see 'nogo --help')", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def whole_in(low: int, high: int):
    """An argparse type: a whole number in [low, high]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [{low}, {high}], got {value}")
        return value
    parse.__name__ = "whole number"
    return parse


MAX_WORKERS = 256
"""The most processes a command starts (--workers)."""
MAX_HEADINGS = 360
"""The most start headings a map goes over (--headings), each a map of its own."""


def percent(fraction: float, digits: int, sign: bool = False) -> str:
    """``fraction`` in per cent with ``digits`` decimals ("+" where ``sign``); a value that rounds to zero
    prints as 0, not "-0.000" (a solver's answer a tolerance's width below an optimum)."""
    value = round(fraction * 100, digits) + 0.0  # -0.0 + 0.0 is 0.0
    return f"{value:+.{digits}f}" if sign else f"{value:.{digits}f}"


def image_path(text: str) -> Path:
    """An output image: a file name with a suffix matplotlib can write."""
    if text.endswith(("/", "\\")) or Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; give a file name such as {text.rstrip('/')}/plot.png")
    if Path(text).suffix.lower() not in IMAGE_SUFFIXES:
        raise argparse.ArgumentTypeError(f"{text!r}: the image type must be one of {', '.join(IMAGE_SUFFIXES)}")
    return Path(text)


def add_scenario_args(p: argparse.ArgumentParser, with_start: bool = True) -> None:
    p.add_argument("--scenario", metavar="FILE.toml|NAME", help="scenario file, or a built-in's name "
                                                                   "(nogo scenarios; default: 'paper')")
    if with_start:
        p.add_argument("--start", nargs=2, type=float, metavar=("X", "Y"), help="override the start")


def load_cli_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario named on the command line, with ``--start`` applied."""
    name = args.scenario or "paper"
    builtin = name in builtin_names() + builtin_names(moving=True) and not Path(name).exists()
    scenario = builtin_scenario(name) if builtin else load_scenario(name)
    start = getattr(args, "start", None)
    return scenario.with_start(*start) if start else scenario


# ---- flags from config dataclasses ------------------------------------------------------------------------


@cache
def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of a dataclass (the string literal that follows its annotation),
    its base dataclasses' included."""
    docs = {}
    for klass in reversed([k for k in cls.__mro__ if dataclasses.is_dataclass(k)]):
        tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        body = tree.body[0].body
        for node, after in itertools.pairwise(body):
            if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) \
                    and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant) \
                    and isinstance(after.value.value, str):
                docs[node.target.id] = " ".join(after.value.value.split())
    return docs


@dataclasses.dataclass(frozen=True)
class Flag:
    """One command-line flag made from a config field."""

    field: str
    kind: Any
    """The field's type, resolved."""
    default: Any

    @property
    def name(self) -> str:
        return "--" + self.field.replace("_", "-")


def config_flags(cls: type, exclude: Iterable[str] = ()) -> list[Flag]:
    """A flag for every field of ``cls`` whose type the command line can spell (numbers, text, choices,
    switches, tuples of whole numbers)."""
    hints = typing.get_type_hints(cls)
    flags = []
    for f in dataclasses.fields(cls):
        if f.name in exclude or _argparse_kwargs(hints[f.name], f.default) is None:
            continue
        flags.append(Flag(f.name, hints[f.name], f.default))
    return flags


def add_flags(group, flags: Iterable[Flag], docs: dict[str, str], seen: set[str] | None = None) -> None:
    for flag in flags:
        if seen is not None:
            if flag.name in seen:
                continue
            seen.add(flag.name)
        default = "" if flag.default in (None, False) else f" (default {flag.default})"
        group.add_argument(flag.name, dest=flag.field, default=None,
                           help=(docs.get(flag.field, "") + default).replace("%", "%%"),
                           **_argparse_kwargs(flag.kind, flag.default))


def given(args: argparse.Namespace, flags: Iterable[Flag]) -> dict[str, Any]:
    """The fields whose flags were given, with their values in the field's type."""
    out = {}
    for flag in flags:
        value = getattr(args, flag.field, None)
        if value is not None:
            out[flag.field] = tuple(value) if isinstance(value, list) else value
    return out


def _argparse_kwargs(kind, default) -> dict[str, Any] | None:
    origin, options = typing.get_origin(kind), typing.get_args(kind)
    if origin is Union or (origin is not None and type(None) in options):  # X | None, Union[...]
        usable = [k for k in options if k is not type(None) and _argparse_kwargs(k, None) is not None]
        return _argparse_kwargs(usable[0], default) if len(usable) == 1 else None
    if origin is Literal:
        return {"choices": options}
    if origin is tuple and options[-1] is Ellipsis and options[0] is int:
        return {"type": int, "nargs": "+", "metavar": "N"}
    if kind is bool:
        return {"action": "store_const", "const": not default}
    if kind in (int, float, str):
        return {"type": typed(kind)}
    return None


def heading_arg(text: str) -> float | str:
    """argparse type of ``--heading``: ``goal`` (the default rule: at the goal), ``auto`` (along the first leg
    of the free vehicle's exact shortest path) or a number of radians."""
    if text in (GOAL_HEADING, AUTO_HEADING):
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {GOAL_HEADING!r}, {AUTO_HEADING!r} or a number of radians, "
                                         f"got {text!r}") from None


def typed(kind):
    """argparse type for a number or text field (whether its value is valid is for the config to say)."""
    def parse(text: str):
        try:
            return kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {kind.__name__ if kind is not float else 'a number'}, "
                                             f"got {text!r}") from None
    parse.__name__ = kind.__name__
    return parse


# ---- the method flags of plan and map ---------------------------------------------------------------------


def method_flags() -> dict[str, list[str]]:
    """Flag field -> the methods whose config has it, over the whole registry."""
    out: dict[str, list[str]] = {}
    for name, m in METHODS.items():
        for flag in config_flags(m.config_class()):
            out.setdefault(flag.field, []).append(name)
    return out


def add_method_options(p: argparse.ArgumentParser, exclude: Iterable[str] = ()) -> None:
    """``--method`` (the registry's names) and every registered planner's options as flags (but the fields in
    ``exclude``, which the command sets itself)."""
    p.add_argument("--method", default="exact", choices=list(METHODS), type=method_name,
                   help="planner: " + "; ".join(f"{n}: {m.summary}" for n, m in METHODS.items()))
    seen: set[str] = set()
    families: dict[str, list[str]] = {}
    for name, m in METHODS.items():
        families.setdefault(m.config, []).append(name)
    for _config, names in families.items():
        cls = METHODS[names[0]].config_class()
        group = p.add_argument_group(f"options of --method {' | '.join(names)}")
        add_flags(group, config_flags(cls, exclude), field_docs(cls), seen)


def method_name(name: str) -> str:
    """``--method``: a registered name, or an old one, resolved with a note on stderr."""
    if name in ALIASES:
        print(f"nogo: note: --method {name} is now --method {ALIASES[name]}", file=sys.stderr)
    return canonical(name)


def method_options(args: argparse.Namespace, exclude: Iterable[str] = ()) -> dict[str, Any]:
    """Planner options from the flags (but ``exclude``'s); a method's flags given to another method are an
    error."""
    options = {}
    for field, methods in method_flags().items():
        value = None if field in exclude else getattr(args, field, None)
        if value is None:
            continue
        if args.method not in methods:
            raise NogoError(f"--{field.replace('_', '-')} applies to --method {' | '.join(methods)} only")
        options[field] = tuple(value) if isinstance(value, list) else value
    return options


def single_threaded_torch() -> None:
    """One torch thread: small networks train faster so on this kind of machine, and runs repeat exactly."""
    import torch  # heavy and optional: only for the commands that train
    torch.set_num_threads(1)


class ProgressBar:
    """A tqdm bar on stderr, made on the first report."""

    def __init__(self, desc: str, unit: str):
        self.desc, self.unit, self.bar = desc, unit, None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit=self.unit, desc=self.desc, dynamic_ncols=True, file=sys.stderr)
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
