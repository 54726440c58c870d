"""The core depends on nothing at the edge: no import from io, sim, ros, viz, cli (not even lazily)."""

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parents[2] / "src" / "base_placement" / "core"


def test_core_imports_only_core():
    offenders = []
    for path in sorted(CORE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0
                     else [])
            offenders += [f"{path.name}: {n}" for n in names
                          if n.startswith("base_placement") and not n.startswith("base_placement.core")]
    assert offenders == []
