"""Every figure a page quotes through ``<!-- figure: ... -->`` is the value in the file its
command wrote (docs/figures/, ``make figures``), and the Makefile reruns every such command."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("docs_hooks_generate", ROOT / "docs" / "hooks" / "generate.py")
generate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(generate)


@pytest.mark.parametrize("page", generate.pages(), ids=lambda p: p.name)
def test_every_quoted_figure_is_its_files_value(page):
    text = page.read_text()
    opened = len(re.findall(r"(?<!`)<!-- figure:", text))  # after a backtick: the syntax, in code
    assert opened == len(generate.FIGURE.findall(text)), f"{page.name}: a malformed figure marker"
    stale = [(m["file"], m["key"], m["value"], generate.figure_value(m["file"], m["key"], m["fmt"]))
             for m in generate.FIGURE.finditer(text)
             if m["value"] != generate.figure_value(m["file"], m["key"], m["fmt"])]
    assert stale == [], "stale figures (run `python docs/hooks/generate.py`): " + repr(stale)


def test_pages_quote_figures_and_make_figures_writes_their_files():
    quoted = {m["file"] for p in generate.pages() for m in generate.FIGURE.finditer(p.read_text())}
    assert quoted, "no page quotes a figure"
    recipe = re.search(r"^figures:.*?\n((?:\t.*\n)+)", (ROOT / "Makefile").read_text(), flags=re.M).group(1)
    assert "docs/hooks/generate.py --run" in recipe
    for name in quoted:
        assert (generate.FIGURE_DIR / f"{name}.json").is_file(), name
    for name, (command, written) in generate.FIGURES.items():
        assert command.startswith("base-placement "), name
        if written is not None:  # the campaign writes where the command says
            assert f"--out {Path(written).parent}" in command, name


def test_a_figure_is_read_scaled_and_formatted():
    doc = "<!-- figure: bench speedup_vs_reference {:.0f}x -->1x<!-- /figure -->"
    assert generate.render_figures(doc) != doc
    with pytest.raises(KeyError):
        generate.figure_value("no-such-file", "x", "{}")
    value = generate.figure_value("bench", "planner_s*1e3", "{:.3f}_ms")
    assert value.endswith(" ms") and float(value.split()[0]) > 0


def test_a_true_or_false_figure_reads_yes_or_no():
    import json

    met = json.loads((generate.FIGURE_DIR / "bench.json").read_text())["goals"]["met"]
    assert generate.figure_value("bench", "goals.met", "{}") == ("yes" if met else "no")
