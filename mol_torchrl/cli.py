"""A command line from a config dataclass: one flag per field, presets, resume from a run's own
config, and every refusal one line on stderr with exit code 2.

The flags' types come from the dataclass's type hints (``typing.get_type_hints``: real types, not
their names): ``bool`` fields are ``--flag/--no-flag``, ``int``/``float``/``str`` fields parse as
such, ``X | None`` as ``X``. Values resolve in this order: the dataclass's defaults, then the
preset's, then the flags given. With ``resume``, the run directory's ``config.json`` is the
truth: a flag that would change it is refused, naming each differing field, unless the field is
one the caller lists as changeable (extending a run's budget, say).

Examples:
    >>> from dataclasses import dataclass
    >>> @dataclass
    ... class Config:
    ...     lr: float = 3e-4
    ...     steps: int = 10
    ...     fast: bool = False
    ...     preset: str | None = None
    >>> cli = ConfigCLI(Config, presets={"long": {"steps": 1000}}, prog="train")
    >>> cli.parse(["--preset", "long", "--lr", "1e-3", "--fast"])
    Config(lr=0.001, steps=1000, fast=True, preset='long')
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import inspect
import io
import json
import sys
import tokenize
import types
import typing
from collections.abc import Callable, Collection, Mapping
from pathlib import Path


class Refusal(Exception):
    """A bad input, refused before any work: one line for the user, no traceback."""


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


class _OneLineParser(argparse.ArgumentParser):
    def error(self, message: str) -> typing.NoReturn:  # argparse prints the usage too: one line is enough
        refuse(self.prog, message)


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _scalar_type(hint) -> type:
    """``int``, ``float``, ``str`` or ``bool`` of a field's type hint (``X | None`` -> ``X``)."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(options) == 1:
            return _scalar_type(options[0])
    if hint in (int, float, str, bool):
        return hint
    raise TypeError(f"ConfigCLI supports int, float, str, bool fields (or X | None); got {hint!r}.")


def _number(kind: type, flag: str):
    """An argparse type that names the flag in its refusal."""

    def parse(text: str):
        try:
            return kind(text)
        except ValueError:
            expected = 'an integer' if kind is int else 'a number'
            raise argparse.ArgumentTypeError(f"{flag} {text!r}: expected {expected}") from None
    return parse


def field_docs(config_class) -> dict[str, str]:
    """Each field's documentation, from the comment on its line in the class's source (``lr: float
    = 3e-4  # the learning rate``) or, failing that, on the lines just above it (as tyro reads them)."""
    try:
        lines = inspect.getsource(config_class).splitlines()
    except (OSError, TypeError):  # no source (a class built at run time): no docs
        return {}
    comments, docs, above = {}, {}, []
    for token in tokenize.generate_tokens(io.StringIO("\n".join(lines)).readline):
        if token.type == tokenize.COMMENT:
            comments[token.start[0]] = token.string.lstrip("#").strip()
    names = {f.name for f in dataclasses.fields(config_class)}
    for number, line in enumerate(lines, 1):
        stripped = line.strip()
        name = stripped.split(":", 1)[0]
        if stripped.startswith("#"):
            above.append(comments.get(number, ""))
        elif name in names and ":" in stripped:
            docs[name] = comments.get(number) or " ".join(above)
            above = []
        else:
            above = []
    return docs


def _help(doc: str, default) -> str:
    shown = "none" if default is None or default == "" else repr(default) if isinstance(default, str) else default
    return f"{doc or '(undocumented)'} (default: {shown})".replace("%", "%%")  # argparse formats % itself


class ConfigCLI:
    """The command line of a config dataclass.

    Args:
        config_class: the dataclass; a ``preset`` field selects a preset, ``resume`` and ``out``
            fields (when present) give the resume behaviour.
        presets: preset name -> field values.
        validate: raises :class:`Refusal` (or ``ValueError``) naming a bad value and what was expected.
        changeable_on_resume: fields a resumed run may change.
        records: keys of config.json that are not fields but records of the run (its provenance):
            left out when a resumed run reads its config.
        prog, description: for the help text.
    """

    def __init__(self, config_class, *, presets: Mapping[str, dict] | None = None,
                 validate: Callable | None = None, changeable_on_resume: Collection[str] = (),
                 records: Collection[str] = (), prog: str | None = None, description: str | None = None):
        self.config_class = config_class
        self.presets = dict(presets or {})
        self.validate = validate
        self.changeable = set(changeable_on_resume)
        self.records = set(records)  # config.json keys that record the run (provenance), not settings
        self.hints = typing.get_type_hints(config_class)
        self.fields = {f.name: f for f in dataclasses.fields(config_class)}
        self.parser = _OneLineParser(prog=prog, description=description)
        docs = field_docs(config_class)
        for name, f in self.fields.items():
            kind = _scalar_type(self.hints[name])
            text = _help(docs.get(name, ""), f.default)
            if name == "preset" and self.presets:
                text = f"{docs.get(name) or 'a preset'}: one of {', '.join(self.presets)} (default: none)"
            if kind is bool:
                self.parser.add_argument(_flag(name), action=argparse.BooleanOptionalAction, default=None, help=text)
            elif kind is str:
                self.parser.add_argument(_flag(name), default=None, metavar="TEXT", help=text)
            else:
                self.parser.add_argument(_flag(name), type=_number(kind, _flag(name)), default=None,
                                         metavar=kind.__name__.upper(), help=text)

    def given(self, argv: list[str] | None) -> dict:
        """The fields the command line sets (a preset's values included, its flags winning)."""
        args = {k: v for k, v in vars(self.parser.parse_args(argv)).items() if v is not None}
        values = {}
        preset = args.get("preset")
        if preset is not None:
            if preset not in self.presets:
                refuse(self.parser.prog, f"--preset {preset!r}: expected one of {sorted(self.presets)}.")
            values.update(self.presets[preset])
        values.update(args)
        return values

    def parse(self, argv: list[str] | None = None):
        """The config of a new run, or of the run ``--out`` holds with ``--resume``; refused (one
        line, exit code 2) if invalid, before anything is written."""
        values = self.given(argv)
        if values.get("resume"):
            values = self._resumed(values)
        config = self.config_class(**values)
        if self.validate is not None:
            try:
                self.validate(config)
            except (Refusal, ValueError) as err:
                refuse(self.parser.prog, str(err))
        return config

    def _resumed(self, given: dict) -> dict:
        """The run's own config with the changeable fields the command line gives."""
        out = Path(given.get("out", self.fields["out"].default))
        saved_path = out / "config.json"
        if not saved_path.is_file():
            refuse(self.parser.prog, f"--resume: {str(out)!r} holds no run (no config.json); "
                   "start it without --resume, or give the run's --out.")
        try:
            saved = json.loads(saved_path.read_text())
        except (OSError, json.JSONDecodeError) as err:
            refuse(self.parser.prog, f"--resume: {saved_path} is unreadable ({err}).")
        saved = {k: v for k, v in saved.items() if k not in self.records}
        unknown = sorted(set(saved) - set(self.fields))
        if unknown:
            refuse(self.parser.prog, f"--resume: {saved_path} has fields this version does not know: {unknown}.")
        differing = [name for name, value in given.items()
                     if name not in self.changeable and name in saved and saved[name] != value]
        if differing:
            detail = ", ".join(f"{_flag(n)} {given[n]!r} (the run has {saved[n]!r})" for n in differing)
            allowed = ", ".join(_flag(n) for n in sorted(self.changeable - {"resume", "out"}))
            refuse(self.parser.prog, f"--resume would change the run: {detail}. A resumed run keeps its config; "
                   f"only {allowed} may change.")
        return {**saved, **{k: v for k, v in given.items() if k in self.changeable}, "resume": True}
