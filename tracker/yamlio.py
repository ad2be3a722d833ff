"""YAML reading that remembers where every value came from (file and line).

``load_yaml(path)`` returns plain Python data (dicts, lists, scalars) and a map from key path
(a tuple of keys and list indices) to the 1-based line of that value, so that validation errors
can name ``file:line`` and the key path. Only the safe YAML subset is accepted (no tags that
build objects); numbers in exponent form (``1e-12``, ``1e7``) are floats, as in YAML 1.2.
Reading is bounded before any value is built: a file is read once (a pipe, a FIFO or a device
such as ``/dev/zero`` included) and refused beyond
``MAX_BYTES``; the composer counts nodes as it builds them and refuses a document of more than
``MAX_NODES`` (a list of 10^7 numbers is refused after 200,000, not parsed whole); alias
expansion is bounded alike (a "billion laughs" file is rejected before it can exhaust memory).

Merge keys follow YAML 1.1 (https://yaml.org/type/merge.html): ``{<<: *base, state: [...]}``
takes the keys of ``base`` and overrides them with the mapping's own; of several merged
mappings (``<<: [*a, *b]``) the earlier wins; a key given twice explicitly stays an error.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from tracker.errors import ScenarioError

MAX_NODES = 200_000
MAX_BYTES = 50_000_000


class _TooManyNodes(Exception):
    """The composer met more than MAX_NODES nodes (raised at the mark of the next one)."""

    def __init__(self, line: int) -> None:
        super().__init__(line)
        self.line = line


class _Loader(yaml.SafeLoader):
    """The safe loader, plus YAML 1.2 floats in exponent form without a dot or a sign: PyYAML
    (YAML 1.1) reads ``1e-12``, ``1e7`` and ``1.0e7`` as strings, so a tiny variance or a
    coordinate of 1e7 m written the usual way would be refused as "not a number".

    The composer counts the nodes it builds (an alias counts once): beyond ``MAX_NODES`` it
    stops, before the rest of the document is parsed."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self.node_count = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self.node_count += 1
        if self.node_count > MAX_NODES:
            raise _TooManyNodes(self.peek_event().start_mark.line + 1)
        return super().compose_node(parent, index)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)

KeyPath = tuple[Any, ...]
_PLAIN_TAGS = ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq")
_MERGE_TAG = "tag:yaml.org,2002:merge"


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
            out: dict[Any, Any] = {}
            for key, key_node, value_node in self.pairs(node, path):
                out[key] = self.convert(value_node, path + (key,))
                self.marks[path + (key,)] = key_node.start_mark.line + 1
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.convert(v, path + (i,)) for i, v in enumerate(node.value)]
        return self.convert_scalar(node)

    def key(self, key_node: yaml.Node, path: KeyPath) -> Any:
        key = self.convert_scalar(key_node)
        if not isinstance(key, str | int | float | bool) or key is None:
            raise ScenarioError("mapping keys must be plain scalars", self.where(key_node, path))
        return key

    def pairs(
        self, node: yaml.MappingNode, path: KeyPath, depth: int = 0
    ) -> list[tuple[Any, yaml.Node, yaml.Node]]:
        """The (key, key node, value node) of a mapping with its merge keys resolved (YAML 1.1):
        the merged mappings' keys first, each overridden by the mapping's own keys, an earlier
        merged mapping over a later one; a key given twice explicitly is an error."""
        if depth > 100:
            raise ScenarioError("merge keys nested too deeply", self.where(node, path))
        own: dict[Any, tuple[yaml.Node, yaml.Node]] = {}
        sources: list[yaml.MappingNode] = []
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
                items = (
                    value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                )
                for src in items:
                    if not isinstance(src, yaml.MappingNode):
                        raise ScenarioError(
                            "a merge key '<<' takes a mapping or a list of mappings (aliases"
                            " *name of mappings)",
                            self.where(key_node, path),
                        )
                    sources.append(src)
                continue
            key = self.key(key_node, path)
            if key in own:
                raise ScenarioError(f"duplicate key {key!r}", self.where(key_node, path + (key,)))
            own[key] = (key_node, value_node)
        merged: dict[Any, tuple[yaml.Node, yaml.Node]] = {}
        for src in sources:
            for key, key_node, value_node in self.pairs(src, path, depth + 1):
                if key not in own and key not in merged:
                    merged[key] = (key_node, value_node)
        return [(k, kn, vn) for k, (kn, vn) in (*merged.items(), *own.items())]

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


_COUNTED_EVENTS = (
    yaml.ScalarEvent,
    yaml.SequenceStartEvent,
    yaml.MappingStartEvent,
    yaml.AliasEvent,
)


def _count_nodes(text: str) -> None:
    """Raise :class:`_TooManyNodes` when ``text`` has more than ``MAX_NODES`` nodes, counted on
    libyaml's events (about 2.5 microseconds a node, before any is built in Python); without
    libyaml, or on a syntax error (reported by the composer with its line), do nothing."""
    if not getattr(yaml, "__with_libyaml__", False):
        return
    n = 0
    try:
        for event in yaml.parse(text, Loader=yaml.CSafeLoader):
            if isinstance(event, _COUNTED_EVENTS):
                n += 1
                if n > MAX_NODES:
                    raise _TooManyNodes(event.start_mark.line + 1)
    except yaml.YAMLError:
        return


def load_yaml_text(text: str, file: str = "<string>") -> tuple[Any, dict[KeyPath, int]]:
    """Parse ``text``; return (data, marks). Raises ScenarioError on any problem; a document of
    more than ``MAX_NODES`` nodes is refused on its parser events, before it is composed."""
    try:
        _count_nodes(text)
        node = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = f":{mark.line + 1}" if mark is not None else ""
        raise ScenarioError(f"not valid YAML: {exc.problem or exc}", f"{file}{line}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"not valid YAML: {exc}", file) from None
    except RecursionError:
        raise ScenarioError("not valid YAML: nested too deeply", file) from None
    except _TooManyNodes as exc:
        raise ScenarioError(
            f"more than {MAX_NODES} values (the limit of a scenario file)",
            f"{file}:{exc.line}",
        ) from None
    if node is None:
        raise ScenarioError("the file is empty", file)
    conv = _Converter(file)
    try:
        return conv.convert(node, ()), conv.marks
    except RecursionError:
        raise ScenarioError(
            "nested too deeply (or a recursive alias)", f"{file}:{node.start_mark.line + 1}"
        ) from None


def _read_bounded(path: str | Path, limit: int) -> bytes | None:
    """The bytes of ``path`` read once, or None beyond ``limit`` bytes: a regular file by its
    size before reading, any other (a pipe, a FIFO, ``/dev/zero``) after ``limit + 1`` bytes
    (as :func:`tracker.io.read_bounded`, which this layer does not import)."""
    with open(path, "rb") as f:
        st = os.fstat(f.fileno())
        if stat.S_ISREG(st.st_mode) and st.st_size > limit:
            return None
        data = f.read(limit + 1)  # one call: at most limit + 1 bytes are held
        while len(data) <= limit:
            more = f.read(limit + 1 - len(data))
            if not more:
                break
            data += more
    return None if len(data) > limit else data


def read_yaml_bytes(path: str | Path) -> bytes:
    """The bytes of a YAML file, read once and at most ``MAX_BYTES`` of them (a pipe, a FIFO
    or a device alike); ScenarioError for a missing, unreadable or larger file."""
    try:
        raw = _read_bounded(path, MAX_BYTES)
    except FileNotFoundError:
        raise ScenarioError("no such file", str(path)) from None
    except IsADirectoryError:
        raise ScenarioError("is a directory, not a scenario file", str(path)) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror or exc}", str(path)) from None
    if raw is None:
        raise ScenarioError(
            f"larger than {MAX_BYTES:,} bytes (the limit of a scenario file)", str(path)
        )
    return raw


def load_yaml_bytes(raw: bytes, file: str) -> tuple[Any, dict[KeyPath, int]]:
    """Parse the bytes of a YAML file; ScenarioError for binary, non-UTF-8 or invalid text."""
    if b"\x00" in raw:
        raise ScenarioError("binary file, not YAML text", file)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"not UTF-8 text (byte {exc.start})", file) from None
    return load_yaml_text(text, file)


def load_yaml(path: str | Path) -> tuple[Any, dict[KeyPath, int]]:
    """Read and parse a YAML file; ScenarioError for a missing, binary, huge or invalid file."""
    return load_yaml_bytes(read_yaml_bytes(path), str(path))
