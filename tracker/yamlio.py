"""YAML reading that remembers where every value came from (file and line).

``load_yaml(path)`` returns plain Python data (dicts, lists, scalars) and a map from key path
(a tuple of keys and list indices) to the 1-based line of that value, so that validation errors
can name ``file:line`` and the key path. Only the safe YAML subset is accepted (no tags that
build objects); numbers in exponent form (``1e-12``, ``1e7``) are floats, as in YAML 1.2.
Alias expansion is bounded: a document that expands to more than ``MAX_NODES`` values (a
"billion laughs" file) is rejected before it can exhaust memory.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from tracker.errors import ScenarioError


class _Loader(yaml.SafeLoader):
    """The safe loader, plus YAML 1.2 floats in exponent form without a dot or a sign: PyYAML
    (YAML 1.1) reads ``1e-12``, ``1e7`` and ``1.0e7`` as strings, so a tiny variance or a
    coordinate of 1e7 m written the usual way would be refused as "not a number"."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)

MAX_NODES = 200_000
MAX_BYTES = 50_000_000
KeyPath = tuple[Any, ...]
_PLAIN_TAGS = ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq")


def format_path(path: KeyPath) -> str:
    """('sensors', 0, 'R') -> 'sensors[0].R'."""
    out = ""
    for p in path:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out or "<document>"


class _Converter:
    def __init__(self, file: str) -> None:
        self.file = file
        self.marks: dict[KeyPath, int] = {}
        self.count = 0
        self.constructor = _Loader("")

    def convert(self, node: yaml.Node, path: KeyPath) -> Any:
        self.count += 1
        if self.count > MAX_NODES:
            raise ScenarioError(
                f"document expands to more than {MAX_NODES} values (alias expansion?)",
                f"{self.file}:{node.start_mark.line + 1}",
            )
        self.marks[path] = node.start_mark.line + 1
        if not isinstance(node, yaml.ScalarNode) and node.tag not in _PLAIN_TAGS:
            raise ScenarioError(
                f"tag {node.tag!r} is not allowed (plain data only)",
                f"{self.file}:{node.start_mark.line + 1}",
            )
        if isinstance(node, yaml.MappingNode):
            self.constructor.flatten_mapping(node)
            out: dict[Any, Any] = {}
            for key_node, value_node in node.value:
                key = self.convert_scalar(key_node)
                if not isinstance(key, str | int | float | bool) or key is None:
                    raise ScenarioError(
                        "mapping keys must be plain scalars", self.where(key_node, path)
                    )
                if key in out:
                    raise ScenarioError(
                        f"duplicate key {key!r}", self.where(key_node, path + (key,))
                    )
                out[key] = self.convert(value_node, path + (key,))
                self.marks[path + (key,)] = key_node.start_mark.line + 1
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.convert(v, path + (i,)) for i, v in enumerate(node.value)]
        return self.convert_scalar(node)

    def convert_scalar(self, node: yaml.Node) -> Any:
        if not isinstance(node, yaml.ScalarNode):
            raise ScenarioError("expected a plain value", f"{self.file}:{node.start_mark.line + 1}")
        try:
            return self.constructor.construct_object(node, deep=True)
        except yaml.constructor.ConstructorError as exc:
            raise ScenarioError(
                f"unsupported YAML value: {exc.problem}", f"{self.file}:{node.start_mark.line + 1}"
            ) from None
        except (ValueError, OverflowError) as exc:  # e.g. an integer with too many digits
            raise ScenarioError(
                f"unsupported YAML value: {exc}", f"{self.file}:{node.start_mark.line + 1}"
            ) from None

    def where(self, node: yaml.Node, path: KeyPath) -> str:
        return f"{self.file}:{node.start_mark.line + 1}: {format_path(path)}"


def load_yaml_text(text: str, file: str = "<string>") -> tuple[Any, dict[KeyPath, int]]:
    """Parse ``text``; return (data, marks). Raises ScenarioError on any problem."""
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = f":{mark.line + 1}" if mark is not None else ""
        raise ScenarioError(f"not valid YAML: {exc.problem or exc}", f"{file}{line}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"not valid YAML: {exc}", file) from None
    except RecursionError:
        raise ScenarioError("not valid YAML: nested too deeply", file) from None
    if node is None:
        raise ScenarioError("the file is empty", file)
    conv = _Converter(file)
    try:
        return conv.convert(node, ()), conv.marks
    except RecursionError:
        raise ScenarioError(
            "nested too deeply (or a recursive alias)", f"{file}:{node.start_mark.line + 1}"
        ) from None


def load_yaml(path: str | Path) -> tuple[Any, dict[KeyPath, int]]:
    """Read and parse a YAML file; ScenarioError for a missing, binary, huge or invalid file."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ScenarioError("no such file", str(path)) from None
    except IsADirectoryError:
        raise ScenarioError("is a directory, not a scenario file", str(path)) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror}", str(path)) from None
    if len(raw) > MAX_BYTES:
        raise ScenarioError(f"file larger than {MAX_BYTES} bytes", str(path))
    if b"\x00" in raw:
        raise ScenarioError("binary file, not YAML text", str(path))
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"not UTF-8 text (byte {exc.start})", str(path)) from None
    return load_yaml_text(text, str(path))
