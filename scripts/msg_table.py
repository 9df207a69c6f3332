"""Print the interface tables of docs/interfaces.md from src/gbc_interfaces (msg/*.msg,
srv/*.srv, action/*.action).

docs/interfaces.md embeds this output between the `<!-- interfaces -->` markers; a test
checks that it is current. `python scripts/msg_table.py --write` updates it in place.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
INTERFACES = ROOT / "src" / "gbc_interfaces"
BEGIN, END = "<!-- interfaces -->", "<!-- /interfaces -->"
ORDER = [
    "ObjectMesh", "SegmentedObject", "Part", "Superquadric", "Grasp", "GraspList", "GripperTranslation",
    "Contact", "Status", "StageTiming", "StageProgress", "ViewSummary",
]


def rows(text: str) -> list[tuple[str, str, str]]:
    """(type, name, comment) for each field or constant line of a .msg section."""
    out = []
    for line in text.splitlines():
        match = re.match(r"\s*([\w/\[\]]+)\s+(\w+)(\s*=\s*[^#]+)?\s*(#\s*(.*))?$", line)
        if not match:
            continue
        kind, name, constant, _, comment = match.groups()
        if constant:
            name = f"{name} = {constant.split('=', 1)[1].strip()}"
        out.append((kind, name, (comment or "").strip().replace("|", "\\|")))
    return out


def table(title: str, fields: list[tuple[str, str, str]]) -> list[str]:
    lines = [f"**{title}**", "", "| field | type | meaning |", "|---|---|---|"]
    lines += [f"| `{name}` | `{kind}` | {comment} |" for kind, name, comment in fields]
    return [*lines, ""]


def render() -> str:
    lines: list[str] = []
    for name in ORDER:
        path = INTERFACES / "msg" / f"{name}.msg"
        header = path.read_text().splitlines()[0].lstrip("# ").strip()
        lines += table(f"gbc_interfaces/msg/{name}: {header}", rows(path.read_text()))
    for path in sorted((INTERFACES / "srv").glob("*.srv")):
        request, response = path.read_text().split("---")
        lines += table(f"gbc_interfaces/srv/{path.stem} request", rows(request))
        lines += table(f"gbc_interfaces/srv/{path.stem} response", rows(response))
    for path in sorted((INTERFACES / "action").glob("*.action")):
        goal, result, feedback = path.read_text().split("---")
        lines += table(f"gbc_interfaces/action/{path.stem} goal", rows(goal))
        lines += table(f"gbc_interfaces/action/{path.stem} result", rows(result))
        lines += table(f"gbc_interfaces/action/{path.stem} feedback", rows(feedback))
    return "\n".join(lines).strip() + "\n"


DOCUMENT = ROOT / "docs" / "interfaces.md"


def print_or_write(text: str, begin: str, end: str, document: Path = DOCUMENT) -> int:
    """Print `text`, or with --write put it into `document` between the two markers."""
    if "--write" in sys.argv:
        readme = document
        content = readme.read_text()
        start, stop = content.index(begin) + len(begin), content.index(end)
        readme.write_text(content[:start] + "\n" + text + content[stop:])
    else:
        sys.stdout.write(text)
    return 0


def main() -> int:
    return print_or_write(render(), BEGIN, END)


if __name__ == "__main__":
    raise SystemExit(main())
