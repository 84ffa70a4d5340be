"""The tables of docs/interface.md, read as the tests compare them with what the code builds."""

import os
import re
from pathlib import Path

DOC = Path(os.environ["FREEFALL_ROOT"]) / "docs" / "interface.md"


def doc_tables() -> dict[str, list[list[str]]]:
    """The rows (cells, backticks removed) of the table under each ``### heading`` of the document."""
    tables: dict[str, list[list[str]]] = {}
    heading = None
    for line in DOC.read_text().splitlines():
        if line.startswith("### "):
            heading = line[4:].strip()
            tables[heading] = []
        elif line.startswith("## "):
            heading = None  # a new section: its tables belong to no ### heading above
        elif heading and line.startswith("|") and not re.fullmatch(r"\|[\s:|-]+\|", line):
            tables[heading].append([cell.strip().replace("`", "") for cell in line.strip().strip("|").split("|")])
    return {heading: rows[1:] for heading, rows in tables.items()}  # without the header row


def documented(heading: str, columns: int) -> list[tuple[str, ...]]:
    tables = doc_tables()
    assert heading in tables, f"docs/interface.md has no section '### {heading}'"
    return [tuple(row[:columns]) for row in tables[heading]]
