"""The command line's grammar: ``key=value`` overrides, ``[a,b]`` lists and variant labels
(``sac_ct[ct.tolerance=0.05 ct.beta=0.3]``), each value parsed to its setting's type
(:mod:`ctjax.settings`), with a one-line :class:`ConfigError` for text that is none of them."""

from __future__ import annotations

import difflib
import typing

from ctjax.errors import ConfigError
from ctjax.settings import (CHOICES, SWEEPABLE, ProgramConfig, RunConfig, broken_rule, build,
                            leaves)

PROGRAM_LEAVES = {leaf.key: leaf for leaf in leaves(ProgramConfig)}
RUN_LEAVES = {leaf.key: leaf for leaf in leaves(RunConfig)}
LEAVES = {**PROGRAM_LEAVES, **RUN_LEAVES}


def _base_type(hint) -> tuple[type, bool]:
    """``(int, True)`` for ``int | None``; ``(float, False)`` for ``float``."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return (args[0], True) if args else (hint, False)


def _type_name(hint) -> str:
    base, optional = _base_type(hint)
    name = {int: "an integer", float: "a number", bool: "true or false", str: "a string"}[base]
    return name + (" or none" if optional else "")


def parse_value(key: str, text: str, known: dict = LEAVES, choices: dict = CHOICES):
    """Converts the text of one override to the type that ``key`` holds among the settings
    ``known`` (a run's, by default), one of its ``choices`` where it has them."""
    hint = known[key].type
    base, optional = _base_type(hint)
    value = text.strip()
    if optional and value.lower() in ("none", "null"):
        return None
    try:
        if base is bool:
            lowered = value.lower()
            if lowered not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError
            parsed = lowered in ("true", "1", "yes")
        elif base is int:
            number = float(value.replace("_", ""))
            if not number.is_integer():
                raise ValueError
            parsed = int(number)
        elif base is float:
            parsed = float(value)
        else:
            parsed = value
    except ValueError:
        raise ConfigError(f"{key}={text!r} is not {_type_name(hint)}") from None
    if key in choices and parsed not in choices[key]:
        raise ConfigError(f"{key}={text!r} is not allowed; allowed: {', '.join(choices[key])}")
    return parsed


def parse_settings(cls, given: dict[str, str], choices: dict | None = None):
    """``cls()``, a dataclass of :mod:`ctjax.settings`' kind, with each ``key: text`` of
    ``given`` parsed to its field's type; an unknown key, a bad value or a value that breaks
    its field's rule is a one-line ConfigError."""
    known = {leaf.key: leaf for leaf in leaves(cls)}
    unknown = next((key for key in given if key not in known), None)
    if unknown is not None:
        raise ConfigError(f"unknown key {unknown!r}; allowed: {', '.join(known)}")
    built = build(cls, {key: parse_value(key, text, known, choices or {})
                        for key, text in given.items()})
    broken = broken_rule(built)
    if broken is not None:
        raise ConfigError(broken)
    return built


def split_top(text: str, separators: str) -> list[str]:
    """``text`` split at ``separators`` outside square brackets; empty items dropped."""
    items, depth, current = [], 0, ""
    for char in text:
        depth += (char == "[") - (char == "]")
        if char in separators and depth == 0:
            items.append(current)
            current = ""
        else:
            current += char
    return [item.strip() for item in [*items, current] if item.strip()]


def list_items(key: str, text: str) -> list[str]:
    inner = text.strip()
    if not (inner.startswith("[") and inner.endswith("]")) or not inner[1:-1].strip():
        raise ConfigError(f"{key}={text!r} is not a list; write e.g. {key}=[a,b]")
    return split_top(inner[1:-1], ",")


def format_value(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def variant_label(algo: str, settings: dict) -> str:
    """``sac_ct[ct.tolerance=0.05 ct.beta=0.3]``, or the algo alone without settings."""
    tags = " ".join(f"{key}={format_value(value)}" for key, value in settings.items())
    return f"{algo}[{tags}]" if tags else algo


def parse_variant(text: str) -> tuple[str, dict]:
    """``(algo, {key: value})`` of a variant label such as ``sac_ct[ct.pairs=random]``; the
    settings inside the brackets are separated by spaces or commas."""
    algo, bracket, rest = text.strip().partition("[")
    if bracket and not rest.endswith("]"):
        raise ConfigError(f"variant {text!r} is not algo[key=value ...]; e.g. "
                          "sac_ct[ct.tolerance=0.05]")
    algo = parse_value("algo", algo.strip())
    settings = {}
    for item in split_top(rest[:-1], ", ") if bracket else []:
        key, sep, value = item.partition("=")
        if not sep or key not in SWEEPABLE or key == "algo":
            raise ConfigError(f"variant {text!r}: {item!r} is not allowed; allowed: "
                              + ", ".join(f"{k}=..." for k in SWEEPABLE if k != "algo"))
        settings[key] = parse_value(key, value)
    return algo, settings


def as_override(key: str, value) -> str:
    """The ``key=value`` argument that gives ``value`` (as saved in ``config.json``)."""
    if value is None:
        return f"{key}=none"
    if isinstance(value, list):
        return f"{key}=[{','.join(str(v) for v in value)}]"
    return f"{key}={format_value(value)}"


def unknown_key_message(key: str) -> str:
    """Names the nearest keys first (``lr`` -> ``sac.lr, td3.lr``), then where the rest are."""
    names = [*LEAVES, "variants"]
    tail = key.rsplit(".", 1)[-1]
    near = [k for k in names if k.rsplit(".", 1)[-1] == tail]
    near += [k for k in difflib.get_close_matches(key, names, n=3, cutoff=0.6) if k not in near]
    hint = f"did you mean {', '.join(near)}? " if near else ""
    return (f"unknown key {key!r}; {hint}python -m ctjax.train --help lists every key")
