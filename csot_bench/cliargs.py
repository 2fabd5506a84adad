"""Typed command lines: a dataclass's fields become argparse options, and user errors end in one line.

Every command of the project (`csot-generate`, `csot-eval`, `csot-train`, ...) keeps its options in one dataclass
whose fields carry a default and a docstring. `add_dataclass_arguments` turns each field into `--field-name`
(type, default and help text from the dataclass, so `--help` shows every default once, from the one place it is
written), and `run_command` gives every command the same error style:

    csot-train: unknown agent 'foo'; registered: [...]

instead of a traceback for what a user typed wrong (a `UsageError` or a `ValueError` raised while the command
checks its input). A parser made with `ArgumentParser` (and its subparsers) reports its own errors the same way
when it parses inside `run_command`: one line naming the (sub)command, exit status 2.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
import sys
import textwrap
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from typing import Any


class UsageError(ValueError):
    """What the user asked for cannot be done; the message says why and what would work.

    `prog` (optional) names the (sub)command that rejected it, for `run_command`'s message.
    """

    def __init__(self, message: str = "", prog: str | None = None) -> None:
        super().__init__(message)
        self.prog = prog


def _format_default(value: Any) -> str:
    if isinstance(value, (tuple, list)):
        return " ".join(str(v) for v in value)
    return str(value)


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Keeps the description's layout and appends each option's default to its help.

    Not appended: a default the help already states (`(default: ...)` in its text), a default of None (not
    given) or empty, and the default of a plain flag (`store_true`). Sequences are shown as their values, a
    `--x/--no-x` option's default as the flag that is in effect.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "%(default)" in text or "(default" in text:
            return text
        if isinstance(action, argparse.BooleanOptionalAction) and isinstance(action.default, bool):
            return f"{text} (default: {action.option_strings[0 if action.default else 1]})"
        if action.default in (None, "", [], (), argparse.SUPPRESS) or action.nargs == 0:
            return text
        if not action.option_strings and action.nargs not in (argparse.OPTIONAL, argparse.ZERO_OR_MORE):
            return text
        return f"{text} (default: {_format_default(action.default).replace('%', '%%')})"


class ArgumentParser(argparse.ArgumentParser):
    """An argparse parser for `run_command`: a command-line error raises `UsageError` (printed as one line,
    `prog: message`, exit status 2) instead of printing the usage and exiting; `HelpFormatter` by default.
    Its subparsers are of this class too."""

    def __init__(self, *args: Any, formatter_class: type = HelpFormatter, **kwargs: Any) -> None:
        super().__init__(*args, formatter_class=formatter_class, **kwargs)

    def error(self, message: str) -> typing.NoReturn:
        raise UsageError(f"{message} (see {self.prog} --help)", prog=self.prog)


def field_docs(cls: type) -> dict[str, str]:
    """Field name -> the docstring written under it (`x: int = 0` then `\"\"\"...\"\"\"`), over the class's MRO."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is object:
            continue
        try:
            source = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        body = ast.parse(source).body[0].body
        for node, nxt in zip(body, body[1:]):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _strip_optional(tp: Any) -> tuple[Any, bool]:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def add_dataclass_arguments(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    cls: type,
    *,
    skip: Iterable[str] = (),
    required: Iterable[str] = (),
    choices: Mapping[str, Iterable[Any]] | None = None,
) -> None:
    """Add `--field-name` for every init field of dataclass `cls` except `skip`.

    Types: `bool` -> `--x/--no-x`; `int`, `float`, `str` (optionally `| None`); `tuple[T, ...]` / `list[T]` ->
    one or more values. A field's `metadata["choices"]` restricts its values, `metadata["metavar"]` names its
    value in the usage (the choices are then listed in the help) and `metadata["help"]` overrides its docstring
    (both plain text: a `%` needs no escaping). `choices` maps field names to allowed values known only when the
    parser is built (a registry's names), overriding the metadata. Fields in `required` must be given on the
    command line.
    """
    skip, required, choices_of = set(skip), set(required), dict(choices or {})
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        if not f.init or f.name in skip:
            continue
        tp, _ = _strip_optional(hints[f.name])
        text = f.metadata.get("help", docs.get(f.name, ""))
        choices = f.metadata.get("choices") if f.name not in choices_of else choices_of[f.name]
        choices = None if choices is None else list(choices)
        if choices is not None and f.metadata.get("metavar"):  # the metavar hides the choices: name them
            text = f"{text} Choices: {', '.join(map(str, choices))}."
        kwargs: dict[str, Any] = {"dest": f.name, "help": text.replace("%", "%%")}
        if choices is not None:
            kwargs["choices"] = choices
        if f.metadata.get("metavar"):
            kwargs["metavar"] = f.metadata["metavar"]
        origin = typing.get_origin(tp)
        if tp is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif origin in (tuple, list):
            args = [a for a in typing.get_args(tp) if a is not Ellipsis]
            kwargs["nargs"] = "+"
            kwargs["type"] = args[0] if args and args[0] in (int, float, str) else str
        elif tp in (int, float, str):
            kwargs["type"] = tp
        else:
            raise TypeError(f"{cls.__name__}.{f.name}: no command-line form for type {tp!r}")
        if f.name in required:
            kwargs["required"] = True
        else:
            kwargs["default"] = _default(f)
        parser.add_argument("--" + f.name.replace("_", "-"), **kwargs)


def dataclass_from_args(cls: type, namespace: argparse.Namespace, **extra: Any) -> Any:
    """An instance of `cls` from the parsed fields of `namespace` (tuples restored), `extra` overriding them."""
    hints = typing.get_type_hints(cls)
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not f.init or not hasattr(namespace, f.name):
            continue
        value = getattr(namespace, f.name)
        tp, _ = _strip_optional(hints[f.name])
        if typing.get_origin(tp) is tuple and isinstance(value, list):
            value = tuple(value)
        values[f.name] = value
    values.update(extra)
    return cls(**values)


def parse_assignments(items: Iterable[str], option: str) -> dict[str, Any]:
    """`["a=1", "b=true", "c=x"]` -> `{"a": 1, "b": True, "c": "x"}` (values read as JSON, else as text)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise UsageError(f"{option} expects KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(text)
        except json.JSONDecodeError:
            out[key] = text
    return out


def check_fields(cls: type, keys: Iterable[str], option: str) -> None:
    """Raise UsageError naming every key that is not an init field of dataclass `cls`."""
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(keys) - names)
    if unknown:
        raise UsageError(f"{option}: unknown field(s) {unknown} of {cls.__name__}; known: {sorted(names)}")


def run_command(prog: str, fn: Callable[[], int | None], errors: tuple[type[BaseException], ...] = ()) -> int:
    """Run `fn`; a UsageError, ValueError or one of `errors` prints `prog: message` and returns 2.

    A UsageError that names its own `prog` (one from `ArgumentParser`, e.g. of a subcommand) is printed with it.
    """
    try:
        return int(fn() or 0)
    except (UsageError, ValueError, *errors) as exc:
        print(f"{getattr(exc, 'prog', None) or prog}: {exc}", file=sys.stderr)
        return 2
