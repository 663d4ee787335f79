"""Safe YAML reading that remembers where everything was written.

`parse(text, file)` composes the YAML node tree with yaml.SafeLoader (nothing is ever
constructed, so no tag can run code) and turns it into a small tree of located values:
`Map`, `Seq` and `Scalar`, each with the `Location` (1-based line and column) of its
value, and every mapping entry with the location of its key.

Scalars keep their source text. A plain scalar that reads as a decimal number (`0.1`,
`-2`, `1e3`, `.5`) is a number, held as an exact Fraction of its text, never through
float; `.inf`, `-.inf` and `.nan` are numbers too (as floats) so that callers can reject
them with a clear message. YAML 1.1's other number spellings (`0x1f`, `0o17`, `1_000`,
`1:30`) are kept as strings: a storyboard writes numbers in decimal. Booleans are YAML's
(`true`/`false`, also `yes`/`no`/`on`/`off`), `~`/`null`/empty are null, timestamps stay
strings. Any tag written in the file (`!!str 1`, `!!python/...`, `!!binary`, `!custom`)
is an error.

Duplicate keys in one mapping are an error; merge keys (`<<: *base`) work as in YAML
1.1, with the mapping's own keys taking precedence. Anchors and aliases work; recursive
aliases and alias bombs are refused.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Union

import yaml

from animator.errors import Location, StoryboardError

_TAG = "tag:yaml.org,2002:"
_DECIMAL = re.compile(r"^[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE]([-+]?\d+))?$")
_INF = re.compile(r"^([-+]?)\.(?:inf|Inf|INF)$")
_NAN = re.compile(r"^\.(?:nan|NaN|NAN)$")
_TRUE = {"yes", "true", "on", "y"}

MAX_NODES = 1_000_000  # scalars, lists and mappings (and keys) after expanding aliases
MAX_DEPTH = 200
#: The most digits a number may be written with (Python converts at most 4,300 digits
#: of a decimal to an integer, and a storyboard needs far fewer).
MAX_DIGITS = 1000
_SURROGATE = re.compile("[\ud800-\udfff]")


@dataclass(eq=False)
class Scalar:
    loc: Location
    text: str  # the scalar as written (after YAML's unquoting/unescaping)
    kind: str  # "str" | "number" | "bool" | "null"
    value: object  # str | Fraction | float (inf/nan only) | bool | None
    quoted: bool = False

    def is_str(self) -> bool:
        return self.kind == "str"


@dataclass(eq=False)
class Seq:
    loc: Location
    items: list["Node"] = field(default_factory=list)


@dataclass(eq=False)
class Entry:
    key: str
    key_loc: Location
    value: "Node"


@dataclass(eq=False)
class Map:
    loc: Location
    entries: dict[str, Entry] = field(default_factory=dict)

    def __contains__(self, key: str) -> bool:
        return key in self.entries

    def get(self, key: str) -> "Node | None":
        entry = self.entries.get(key)
        return entry.value if entry else None

    def key_loc(self, key: str) -> Location:
        return self.entries[key].key_loc

    def keys(self) -> list[str]:
        return list(self.entries)


Node = Union[Scalar, Seq, Map]


@dataclass(frozen=True)
class Document:
    root: Node | None  # None for an empty file
    locations: dict[str, Location]  # dotted path -> location of the key (or list item)


def _loc(file: str, mark) -> Location:
    return Location(file, mark.line + 1, mark.column + 1)


def _short_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG):] if tag.startswith(_TAG) else tag


def digit_count(text: str) -> int:
    """How many digits the number `text` is written with (its exponent's included)."""
    return sum(c.isdigit() for c in text)


def number_from_text(text: str) -> Fraction | float | None:
    """The exact value of a decimal literal, inf/nan as floats, None if not a number
    (nor one of more than MAX_DIGITS digits, which the reader refuses where written)."""
    m = _DECIMAL.match(text)
    if m and digit_count(text) > MAX_DIGITS:
        return None
    if m:
        exponent = m.group(1)
        if exponent is not None and abs(int(exponent)) > 1000:
            return float("-inf") if text.startswith("-") else float("inf")
        return Fraction(text)
    m = _INF.match(text)
    if m:
        return float("-inf") if m.group(1) == "-" else float("inf")
    if _NAN.match(text):
        return float("nan")
    return None


class _Builder:
    def __init__(self, file: str):
        self.file = file
        self.locations: dict[str, Location] = {}
        self._locs: dict[int, Location] = {}
        self._sizes: dict[int, int] = {}
        self._active: set[int] = set()

    def fail(self, message: str, mark) -> None:
        raise StoryboardError(message, _loc(self.file, mark))

    def loc(self, node: yaml.Node) -> Location:
        key = id(node)
        loc = self._locs.get(key)
        if loc is None:
            loc = self._locs[key] = _loc(self.file, node.start_mark)
        return loc

    def measure(self, node: yaml.Node, depth: int = 0) -> int:
        """How many values `node` expands to (aliases counted each time they are used).

        Refuses recursive aliases, absurd nesting, and more than MAX_NODES values
        (the "billion laughs" of nested aliases), before anything is built.
        """
        key = id(node)
        size = self._sizes.get(key)
        if size is not None:
            return size
        if key in self._active:
            self.fail("this alias refers to the mapping or list it is inside of; "
                      "recursive YAML structures are not allowed", node.start_mark)
        if depth > MAX_DEPTH:
            self.fail(f"the storyboard is nested more than {MAX_DEPTH} levels deep",
                      node.start_mark)
        size = 1
        if isinstance(node, (yaml.SequenceNode, yaml.MappingNode)):
            self._active.add(key)
            children = (node.value if isinstance(node, yaml.SequenceNode)
                        else [n for pair in node.value for n in pair])
            for child in children:
                size += self.measure(child, depth + 1)
                if size > MAX_NODES:
                    break
            self._active.discard(key)
        if size > MAX_NODES:
            self.fail(f"the storyboard expands to more than {MAX_NODES:,} values "
                      "(aliases repeating aliases?); write it out plainly", node.start_mark)
        self._sizes[key] = size
        return size

    def build(self, node: yaml.Node, path: str | None, depth: int) -> Node:
        """Build the located value of `node`; record locations under `path` (if any)."""
        loc = self.loc(node)
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, loc)
        if isinstance(node, yaml.SequenceNode):
            if node.tag != _TAG + "seq":
                self.bad_tag(node)
            seq = Seq(loc)
            for i, item in enumerate(node.value):
                item_path = self.join(path, str(i))
                if item_path is not None:
                    self.locations[item_path] = self.loc(item)
                seq.items.append(self.build(item, item_path, depth + 1))
            return seq
        if isinstance(node, yaml.MappingNode):
            if node.tag != _TAG + "map":
                self.bad_tag(node)
            return self.mapping(node, loc, path, depth)
        self.fail("unsupported YAML node", node.start_mark)  # pragma: no cover
        raise AssertionError

    def bad_tag(self, node: yaml.Node) -> None:
        self.fail(_TAG_MESSAGE.format(tag=_short_tag(node.tag)), node.start_mark)

    def scalar(self, node: yaml.ScalarNode, loc: Location) -> Scalar:
        tag, text = node.tag, node.value
        quoted = node.style in ("'", '"')
        self.check_text(text, node)
        if tag == _TAG + "str":
            if node.style is None:
                value = number_from_text(text)
                if value is not None:
                    return Scalar(loc, text, "number", value)
            return Scalar(loc, text, "str", text, quoted)
        if tag in (_TAG + "int", _TAG + "float"):
            value = number_from_text(text)
            if value is not None:
                return Scalar(loc, text, "number", value)
            return Scalar(loc, text, "str", text)  # 0x1f, 1_000, 1:30: not decimal
        if tag == _TAG + "bool":
            return Scalar(loc, text, "bool", text.lower() in _TRUE)
        if tag == _TAG + "null":
            return Scalar(loc, text, "null", None)
        if tag == _TAG + "timestamp":
            return Scalar(loc, text, "str", text)
        self.bad_tag(node)
        raise AssertionError

    def check_text(self, text: str, node: yaml.ScalarNode) -> None:
        """A scalar's text: a number of at most MAX_DIGITS digits, no lone surrogate."""
        surrogate = _SURROGATE.search(text)
        if surrogate:
            self.fail(f"the text holds '\\u{ord(surrogate.group()):04x}', half of a UTF-16 "
                      "surrogate pair, which is not a character; write the character "
                      "itself (or its \\U escape)", node.start_mark)
        if node.style is None and _DECIMAL.match(text) and digit_count(text) > MAX_DIGITS:
            self.fail(f"this number is written with {digit_count(text):,} digits; a "
                      f"storyboard's numbers have at most {MAX_DIGITS:,}", node.start_mark)

    def mapping(self, node: yaml.MappingNode, loc: Location, path: str | None,
                depth: int) -> Map:
        result = Map(loc)
        explicit: dict[str, yaml.Node] = {}
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                self.fail("a mapping key must be a plain name, not a list or mapping",
                          key_node.start_mark)
            if key_node.tag == _TAG + "merge":
                continue
            if key_node.tag not in (_TAG + "str", _TAG + "int", _TAG + "float",
                                    _TAG + "bool", _TAG + "null", _TAG + "timestamp"):
                self.bad_tag(key_node)
            key = key_node.value
            self.check_text(key, key_node)
            if key in explicit:
                first = explicit[key].start_mark
                where = f"{path} " if path else "this mapping "
                self.fail(f"duplicate key '{key}' in {where}"
                          f"(first written at line {first.line + 1}); "
                          "each key may appear once", key_node.start_mark)
            explicit[key] = key_node
        for key_node, value_node in node.value:
            if key_node.tag == _TAG + "merge":
                for source in self.merge_sources(value_node, depth):
                    for key, entry in source.entries.items():
                        if key not in explicit and key not in result.entries:
                            result.entries[key] = entry
                            sub = self.join(path, key)
                            if sub is not None:
                                self.locations.setdefault(sub, entry.key_loc)
                continue
            key = key_node.value
            key_loc = self.loc(key_node)
            sub = self.join(path, key)
            if sub is not None:
                self.locations[sub] = key_loc
            value = self.build(value_node, sub, depth + 1)
            result.entries.pop(key, None)
            result.entries[key] = Entry(key, key_loc, value)
        return result

    def merge_sources(self, node: yaml.Node, depth: int) -> list[Map]:
        nodes = node.value if isinstance(node, yaml.SequenceNode) else [node]
        sources = []
        for item in nodes:
            if not isinstance(item, yaml.MappingNode):
                self.fail("a merge key '<<' takes a mapping (or a list of mappings), "
                          "usually an alias like *defaults", item.start_mark)
            built = self.build(item, None, depth + 1)  # its own keys are recorded where written
            assert isinstance(built, Map)
            sources.append(built)
        return sources

    @staticmethod
    def join(path: str | None, key: str) -> str | None:
        if path is None:
            return None
        return f"{path}.{key}" if path else key


class _TagWritten(Exception):
    """A tag written in the file (raised while composing, turned into a StoryboardError)."""

    def __init__(self, tag: str, mark) -> None:
        super().__init__(tag)
        self.tag = tag
        self.mark = mark


class _Loader(yaml.SafeLoader):
    """The safe loader, refusing every tag written in the file (`!!str 1`, `!!python/...`,
    `!custom`, `! x`) as it meets it: a storyboard's values are typed by how they are
    written, never by a tag."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if not isinstance(event, yaml.AliasEvent) and getattr(event, "tag", None) is not None:
            raise _TagWritten(event.tag, event.start_mark)
        return super().compose_node(parent, index)


_TAG_MESSAGE = ("YAML tag '{tag}' is not allowed: a storyboard holds only plain mappings, "
                "lists, strings, numbers and booleans")
_FLOW_END = re.compile(r"^expected ',' or '[}\]]'")
_COMMENT = re.compile(r"(?:^|(?<=[\s\[{,]))#")  # where YAML reads '#' as a comment
_HEX_AFTER = re.compile(r"#([0-9A-Fa-f]{3}(?:[0-9A-Fa-f]{3})?)\b")


def _comment_in_flow(error: yaml.YAMLError, file: str, text: str) -> StoryboardError | None:
    """An unclosed flow mapping or list whose line holds a '#' where a comment may start
    (after a space, a bracket or a comma): the '#' began a comment (`{color: #d8c3a5}`), so YAML never saw the closing bracket. The
    error YAML reports is on a later line; this one points at the '#'."""
    problem = getattr(error, "problem", None) or ""
    start = getattr(error, "context_mark", None)
    end = getattr(error, "problem_mark", None)
    if not _FLOW_END.match(problem) or start is None or end is None:
        return None
    lines = text.splitlines()
    for number in range(start.line, min(end.line + 1, len(lines))):
        line = lines[number]
        begin = start.column if number == start.line else 0
        for found in _COMMENT.finditer(line, begin):
            before = line[begin:found.start()]
            if before.count('"') % 2 or before.count("'") % 2:
                continue  # inside a quoted string
            kind = "mapping" if _FLOW_END.match(problem).group().endswith("'}'") else "list"
            hexed = _HEX_AFTER.match(line, found.start())
            fix = (f'quote the color: "#{hexed.group(1)}"' if hexed
                   else "quote the value that starts with '#'")
            return StoryboardError(
                f"'#' starts a YAML comment here, so the rest of this line is not read and "
                f"the flow {kind} opened at line {start.line + 1} is never closed; {fix}",
                Location(file, number + 1, found.start() + 1))
    return None


def _yaml_error(error: yaml.YAMLError, file: str, text: str) -> StoryboardError:
    mark = getattr(error, "problem_mark", None) or getattr(error, "context_mark", None)
    if isinstance(error, yaml.reader.ReaderError):
        before = text[: error.position]
        line = before.count("\n") + 1
        col = error.position - (before.rfind("\n") + 1) + 1
        return StoryboardError(f"YAML: the file holds a character YAML does not allow "
                               f"({error.character!r}): {error.reason}",
                               Location(file, line, col))
    comment = _comment_in_flow(error, file, text)
    if comment is not None:
        return comment
    problem = getattr(error, "problem", None) or str(error)
    context = getattr(error, "context", None)
    message = f"YAML syntax error: {problem}"
    if context:
        context_mark = getattr(error, "context_mark", None)
        if context_mark is not None and mark is not None and context_mark is not mark:
            message += f" ({context} at line {context_mark.line + 1})"
        else:
            message += f" ({context})"
    if mark is None:
        return StoryboardError(message, Location(file, 1, 1))
    return StoryboardError(message, _loc(file, mark))


def parse(text: str, file: str) -> Document:
    """Compose `text` safely and return its located value tree (None if empty)."""
    try:
        node = yaml.compose(text, Loader=_Loader)
    except _TagWritten as written:
        raise StoryboardError(_TAG_MESSAGE.format(tag=_short_tag(written.tag)),
                              _loc(file, written.mark)) from None
    except yaml.YAMLError as error:
        raise _yaml_error(error, file, text) from None
    except RecursionError:
        raise StoryboardError("YAML: the storyboard is nested too deeply",
                              Location(file, 1, 1)) from None
    if node is None:
        return Document(None, {})
    builder = _Builder(file)
    builder.measure(node)
    root = builder.build(node, "", 0)
    return Document(root, builder.locations)


def render(node: Node | None, limit: int = 60) -> str:
    """A short source-like rendering of a value, for 'got ...' in messages."""
    text = _render(node)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _render(node: Node | None) -> str:
    if node is None:
        return "nothing"
    if isinstance(node, Scalar):
        if node.kind == "null":
            return "nothing" if node.text in ("", "~") else node.text
        if node.kind == "str":
            return f"'{node.text}'"
        return node.text
    if isinstance(node, Seq):
        return "[" + ", ".join(_render(i) for i in node.items) + "]"
    return "{" + ", ".join(f"{k}: {_render(e.value)}" for k, e in node.entries.items()) + "}"


def kind_name(node: Node | None) -> str:
    """'a mapping', 'a list', 'the string ...' etc., for type errors."""
    if node is None or (isinstance(node, Scalar) and node.kind == "null"):
        return "nothing"
    if isinstance(node, Map):
        return "a mapping"
    if isinstance(node, Seq):
        return "a list"
    if node.kind == "str":
        return f"the string {render(node)}"
    if node.kind == "bool":
        return f"the boolean {node.text}"
    return f"the number {node.text}"
