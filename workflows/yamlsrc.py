"""YAML loading that remembers where every value came from.

PyYAML's composer keeps a mark (line, column) on every node; we walk the node tree once
and record ``path -> (file, line)`` so that a schema error can name the file and line of
the offending value. Duplicate keys, which PyYAML silently accepts (the last one wins),
are refused here: in a study file a duplicated key is always a mistake.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

Path_ = tuple[str | int, ...]


@dataclass(frozen=True)
class Origin:
    """Where a value was written: a file and a 1-based line, or a command-line option."""

    source: str
    line: int | None = None

    def __str__(self) -> str:
        return f"{self.source}:{self.line}" if self.line is not None else self.source


class StudyError(ValueError):
    """A mistake in a study, reported before any run starts.

    The message names the file (or option), the line, the field and what was expected.
    Several problems found at once are reported together.
    """

    def __init__(self, problems: list[str] | str):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(self.problems))


@dataclass
class Located:
    """A YAML document as plain Python data plus the origin of every node."""

    data: Any
    origins: dict[Path_, Origin] = field(default_factory=dict)

    def origin(self, path: Path_) -> Origin | None:
        """The origin of ``path`` or of its nearest ancestor that has one."""
        path = tuple(path)
        while True:
            if path in self.origins:
                return self.origins[path]
            if not path:
                return None
            path = path[:-1]


def _walk(node: yaml.Node, path: Path_, source: str, out: dict[Path_, Origin], problems: list):
    out[path] = Origin(source, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key_node, value_node in node.value:
            key = key_node.value
            line = key_node.start_mark.line + 1
            if key in seen:
                problems.append(
                    f"{source}:{line}: duplicate key {'.'.join(map(str, (*path, key)))!r} "
                    f"(first defined on line {seen[key]}); expected each key once"
                )
            seen[key] = line
            # The key's own line is where a reader looks for the value.
            _walk(value_node, (*path, key), source, out, problems)
            out[(*path, key)] = Origin(source, line)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, (*path, i), source, out, problems)


def load_yaml(path: str | Path) -> Located:
    """Load one YAML document, keeping the line of every key and list item."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise StudyError(f"{source}: cannot read the study file ({exc.strerror})") from None
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise StudyError(f"{source}:1: the file is empty; expected a mapping of study keys")
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = mark.line + 1 if mark else None
        raise StudyError(f"{Origin(source, line)}: not valid YAML: {exc.problem}") from None
    finally:
        loader.dispose()
    origins: dict[Path_, Origin] = {}
    problems: list[str] = []
    _walk(node, (), source, origins, problems)
    if problems:
        raise StudyError(problems)
    return Located(data, origins)
