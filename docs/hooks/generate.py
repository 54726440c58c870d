"""MkDocs hook: the pages that must not drift from the code are generated when the site is built.

* ``<!-- cli-reference -->`` becomes the reference of every command, from the Typer app itself
  (Typer's Markdown generator over the Click tree).
* ``<!-- api: PACKAGE -->`` becomes one mkdocstrings block (``::: module``) per module of the
  package, found in the source tree (``src/``), so a new module appears without editing the page.
"""

from __future__ import annotations

import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
CLI_MARKER = "<!-- cli-reference -->"
API_MARKER = re.compile(r"<!-- api: ([\w.]+) -->")


def on_page_markdown(markdown: str, page, config, files) -> str:  # noqa: ANN001, ARG001 - MkDocs' hook signature
    if CLI_MARKER in markdown:
        markdown = markdown.replace(CLI_MARKER, cli_reference())
    return API_MARKER.sub(lambda m: api_blocks(m.group(1)), markdown)


def cli_reference() -> str:
    import typer
    from typer.cli import get_docs_for_click

    from base_placement.cli.main import command

    cli = command()
    text = get_docs_for_click(obj=cli, ctx=typer.Context(cli), name="base-placement")
    # the page has its own title: every generated heading goes one level down
    return "\n".join("#" + line if line.startswith("#") else line for line in text.splitlines())


def modules(package: str) -> list[str]:
    """``package`` and its public modules and subpackages (no leading underscore), sorted."""
    root = SRC.joinpath(*package.split("."))
    if not root.is_dir():
        return [package]
    found = [package]
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        if any(p.startswith("_") for p in parts[len(package.split(".")):]) or "packages" in parts:
            continue
        name = ".".join(parts)
        if name not in found:
            found.append(name)
    return found


def api_blocks(package: str) -> str:
    return "\n\n".join(f"::: {name}\n    options:\n      show_root_heading: true\n      members_order: source"
                       for name in modules(package))
