"""Reading input files safely: every failure is one ScenarioError naming the file.

Every input file (scenario, sweep, variants and path CSV files) is read by
:func:`read_input_text` / :func:`read_toml`: a file that is missing, unreadable, not
UTF-8, larger than :data:`MAX_INPUT_BYTES` or nested deeper than :data:`MAX_DEPTH`
raises :class:`~platoonlab.errors.ScenarioError`.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from platoonlab.errors import ScenarioError

#: Deepest nesting of tables and arrays accepted in an input file.
MAX_DEPTH = 32
#: Largest input file read (bytes).
MAX_INPUT_BYTES = 64 * 1024 * 1024


def read_input_text(path: Path, what: str) -> str:
    """The text of an input file; missing, unreadable, huge or non-UTF-8 files raise ScenarioError.

    Parameters
    ----------
    path : pathlib.Path
        The file; at most :data:`MAX_INPUT_BYTES` bytes of UTF-8 text.
    what : str
        What the file is (``scenario file``, ``path.file:``, …), put at the start of
        every error message.
    """
    path = Path(path)
    if not path.is_file():
        kind = "is a folder, not a file" if path.is_dir() else "does not exist"
        raise ScenarioError(f"{what} {str(path)!r} {kind}")
    try:
        size = path.stat().st_size
        if size > MAX_INPUT_BYTES:
            raise ScenarioError(
                f"{what} {path.name!r}: {size} bytes is over the {MAX_INPUT_BYTES} byte limit"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{what} {path.name!r}: cannot read it: {exc.strerror}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ScenarioError(
            f"{what} {path.name!r}: not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line})"
        ) from None


def check_depth(doc: Any, where: str, limit: int = MAX_DEPTH) -> None:
    """Raise ScenarioError when tables / arrays of ``doc`` nest deeper than ``limit``.

    Walks the document with an explicit stack, so a deep document cannot exhaust the
    interpreter's recursion limit.

    Parameters
    ----------
    doc : object
        A parsed document: dicts and lists, nested, with anything else as leaves.
    where : str
        What the document is (a file name), put before the error message.
    limit : int
        Deepest nesting accepted (levels of dicts and lists).
    """
    stack: list[tuple[Any, int]] = [(doc, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > limit:
            raise ScenarioError(f"{where}: tables or arrays nested deeper than {limit} levels")
        if isinstance(node, dict):
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node)


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """Parse a TOML input file; every failure raises ScenarioError naming the file.

    Parameters
    ----------
    path : pathlib.Path
        The TOML file, read by :func:`read_input_text`.
    what : str
        What the file is (``scenario file``, ``sweep file``, …), in the messages of a
        file that cannot be read; a file that does not parse is named by its name.

    Returns
    -------
    dict
        The parsed document, nested no deeper than :data:`MAX_DEPTH`.
    """
    path = Path(path)
    text = read_input_text(path, what)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path.name}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{path.name}: tables or arrays nested deeper than {MAX_DEPTH} levels") from None
    check_depth(doc, path.name)
    return doc
