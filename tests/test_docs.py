"""The documentation site builds in strict mode (a broken link or a missing reference fails), its
CLI reference covers every command of the Typer app, and the README's links resolve."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    for module in ("mkdocs", "material", "mkdocstrings_handlers.python"):
        pytest.importorskip(module)
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1",
           "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out


def test_the_site_has_every_page(site):
    nav = re.findall(r":\s*([\w/-]+)\.md\s*$", (ROOT / "mkdocs.yml").read_text(), flags=re.M)
    assert len(nav) >= 12
    for page in nav:
        index = site / (page[: -len("index")] if page.endswith("index") else page + "/") / "index.html"
        assert index.is_file(), page


def test_the_cli_reference_covers_every_command(site):
    from base_placement.cli.main import command

    def paths(cmd, prefix):
        yield prefix
        for name, sub in (getattr(cmd, "commands", None) or {}).items():
            yield from paths(sub, f"{prefix} {name}")

    html = (site / "cli" / "index.html").read_text()
    for path in paths(command(), "base-placement"):
        assert f"<code>{path}</code>" in html, path


def test_the_api_reference_is_generated(site):
    core = (site / "api" / "core" / "index.html").read_text()
    assert "base_placement.core.planner.plan_placements" in core


def test_readme_links_resolve():
    readme = (ROOT / "README.md").read_text()
    links = [l for l in re.findall(r"\]\(([^)#\s]+)", readme) if "://" not in l]
    assert links, "the README links to the docs"
    missing = [l for l in links if not (ROOT / l).exists()]
    assert missing == []


def test_the_cli_reference_in_the_repository_is_current():
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_hooks_generate", ROOT / "docs" / "hooks" / "generate.py")
    generate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generate)
    page = (ROOT / "docs" / "cli.md").read_text()
    assert generate.with_cli_reference(page) == page, "run `python docs/hooks/generate.py`"
    assert "`--d-min M`: Minimum reach (m).  [default: 0.5" in page  # defaults are in it
    assert len(page.splitlines()) > 200
