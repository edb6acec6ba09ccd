"""Command lines whose every refusal is one line on stderr with exit code 2, as argparse's are.

:func:`tyro_cli` builds a dataclass from the command line with tyro (help from the fields'
comments, choices from ``Literal`` types), its parse errors turned into that one line;
:class:`Refusal` is what a check raises for :func:`refusals` to turn into it.
"""

from __future__ import annotations

import contextlib
import sys
import typing
from collections.abc import Sequence

import tyro


class Refusal(Exception):
    """A bad input, refused before any work: one line for the user, no traceback."""


def first_paragraph(doc: str) -> str:
    """A module docstring's first paragraph as one line: a script's ``--help`` description."""
    return " ".join(doc.strip().split("\n\n")[0].split())


def refuse(prog: str, message: str) -> typing.NoReturn:
    """Print ``prog: error: message`` (one line) on stderr and exit with code 2, as argparse does."""
    print(f"{prog}: error: {' '.join(str(message).split())}", file=sys.stderr)
    raise SystemExit(2)


@contextlib.contextmanager
def refusals(prog: str):
    """Inside, a :class:`Refusal` becomes :func:`refuse`'s one line and exit code 2."""
    try:
        yield
    except Refusal as err:
        refuse(prog, str(err))


_REGISTRY = tyro.constructors.ConstructorRegistry()


@_REGISTRY.primitive_rule
def _numbers(info: tyro.constructors.PrimitiveTypeInfo):
    """int and float flags whose bad value is refused as argparse's are: "'abc': expected a number"."""
    if info.type not in (int, float) or info._primitive_spec is not None:
        return None
    kind = info.type

    def parse(args: list[str]):
        try:
            return kind(args[0])
        except ValueError:
            raise ValueError(f"{args[0]!r}: expected {'an integer' if kind is int else 'a number'}") from None

    return tyro.constructors.PrimitiveConstructorSpec(
        nargs=1, metavar=kind.__name__.upper(), instance_from_str=parse, str_from_instance=lambda x: [str(x)],
        is_instance=lambda x: isinstance(x, (int, float) if kind is float else int) and not isinstance(x, bool))


def _flag_of(event) -> str:
    argument = getattr(event, "argument", None)
    return argument.lowered.name_or_flags[0] if argument is not None else "arguments"


def _refusal(event) -> typing.NoReturn:
    """tyro's parse error as one line, ``--flag value: what was expected`` (its hook: tyro's own
    box, drawn in utf-8 or ascii by the terminal, is not read)."""
    errors = tyro._errors
    if isinstance(event, errors.InstantiationFailure):
        raise Refusal(f"{_flag_of(event)} {event.message}")
    if isinstance(event, errors.InvalidChoice):
        raise Refusal(f"{_flag_of(event)} {event.value!r}: expected one of {', '.join(event.choices)}.")
    if isinstance(event, errors.BadValue):
        if event.reason == "too_few_values":  # the flag without its value (each of ours takes one)
            raise Refusal(f"{_flag_of(event)}: expected a value after it (see --help).")
        raise Refusal(f"{_flag_of(event)} {event.offending_value!r}: {event.reason}")
    if isinstance(event, errors.UnrecognizedArgs):
        raise Refusal(f"unrecognized arguments: {' '.join(event.tokens)} (see --help).")
    raise Refusal(f"{type(event).__name__}: see --help.")


def tyro_cli(config_class: type, argv: Sequence[str] | None, *, default, prog: str, description: str):
    """``config_class`` from ``argv`` by tyro, nested fields as flat flags (``--num-envs``); a parse
    error is refused in one line (exit code 2), ``--help`` prints tyro's help (exit code 0)."""
    with refusals(prog), tyro._errors.on_parse_error(_refusal):
        return tyro.cli(config_class, args=list(sys.argv[1:] if argv is None else argv), default=default,
                        prog=prog, description=description, config=(tyro.conf.OmitArgPrefixes,), registry=_REGISTRY)
