"""MkDocs hook: the pages that must not drift from the code are generated when the site is built.

* ``<!-- cli-reference -->...<!-- /cli-reference -->`` holds the reference of every command, from
  the Typer app itself (Typer's Markdown generator over the Click tree), with every option's
  default: the build regenerates it, and ``python docs/hooks/generate.py`` writes it into
  ``docs/cli.md`` so that the page in the repository is the reference too (``tests/test_docs.py``
  fails when it is stale).
* ``<!-- api: PACKAGE -->`` becomes one mkdocstrings block (``::: module``) per module of the
  package, found in the source tree (``src/``), so a new module appears without editing the page.
* ``<!-- figure: FILE KEY FORMAT -->VALUE<!-- /figure -->`` gets VALUE from ``docs/figures/FILE.json``,
  what the command :data:`FIGURES` names for it wrote (``make figures`` reruns them all): the
  value at the dotted KEY, through the Python format FORMAT (``{:.1f}x``). The page carries the
  value too, so it reads as it is; ``python docs/hooks/generate.py`` rewrites every page's values
  from the files, and ``tests/test_doc_figures.py`` fails when a page's value and its file differ.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
FIGURE_DIR = ROOT / "docs" / "figures"
CLI_MARKER = "<!-- cli-reference -->"
CLI_END = "<!-- /cli-reference -->"
CLI_PAGE = ROOT / "docs" / "cli.md"
API_MARKER = re.compile(r"<!-- api: ([\w.]+) -->")
FIGURE = re.compile(r"(?<!`)<!-- figure: (?P<file>[\w-]+) (?P<key>[\w.]+(?:\*[\d.e+-]+)?) (?P<fmt>\S+) -->"
                    r"(?P<value>.*?)<!-- /figure -->")

#: (A marker right after a backtick is code in the prose, showing the syntax: left alone.)
#: Each figure file's source: the command that writes it (run from the repository root) and the
#: file it writes (None: its stdout). ``python docs/hooks/generate.py --run`` (``make figures``)
#: runs them and copies what they wrote into ``docs/figures/<name>.json``; a campaign resumes
#: where it stopped, so only its first run takes long.
_CAMPAIGN = "base-placement sim experiment --workers 2 --resume"
FIGURES = {
    "bench": ("base-placement bench --json", None),
    "bench-profile": ("base-placement bench --profile --json", None),
    "campaign-hsr-paper": (f"{_CAMPAIGN} --approaches proposed --trials 5 --out out/campaigns/hsr-paper",
                           "out/campaigns/hsr-paper/summary.json"),
    "campaign-hsr-clutter": (f"{_CAMPAIGN} --scenario clutter --select cell --approaches proposed --trials 5 "
                             "--out out/campaigns/hsr-clutter", "out/campaigns/hsr-clutter/summary.json"),
    "campaign-hsr-random": (f"{_CAMPAIGN} --scenario random --scenes 100 --trials 1 --select cell --approaches proposed "
                            "--out out/campaigns/hsr-random", "out/campaigns/hsr-random/summary.json"),
    "campaign-stretch-paper": (f"{_CAMPAIGN} --robot stretch3 --approaches proposed,baseline --trials 5 "
                               "--out out/campaigns/stretch-paper", "out/campaigns/stretch-paper/summary.json"),
    "campaign-stretch-clutter": (f"{_CAMPAIGN} --robot stretch3 --scenario clutter --select cell --approaches proposed "
                                 "--trials 5 --out out/campaigns/stretch-clutter",
                                 "out/campaigns/stretch-clutter/summary.json"),
    "campaign-stretch-random": (f"{_CAMPAIGN} --robot stretch3 --scenario random --scenes 100 --trials 1 --select cell "
                                "--approaches proposed --out out/campaigns/stretch-random",
                                "out/campaigns/stretch-random/summary.json"),
    # The same campaigns on another seed (one the planner was not tuned on).
    "campaign-hsr-clutter-seed1": (f"{_CAMPAIGN} --scenario clutter --select cell --approaches proposed --trials 5 "
                                   "--seed 1 --out out/campaigns/hsr-clutter-seed1",
                                   "out/campaigns/hsr-clutter-seed1/summary.json"),
    "campaign-hsr-random-seed1": (f"{_CAMPAIGN} --scenario random --scenes 100 --trials 1 --select cell "
                                  "--approaches proposed --seed 1 --out out/campaigns/hsr-random-seed1",
                                  "out/campaigns/hsr-random-seed1/summary.json"),
    "campaign-stretch-clutter-seed1": (f"{_CAMPAIGN} --robot stretch3 --scenario clutter --select cell --approaches proposed "
                                       "--trials 5 --seed 1 --out out/campaigns/stretch-clutter-seed1",
                                       "out/campaigns/stretch-clutter-seed1/summary.json"),
    "campaign-stretch-random-seed1": (f"{_CAMPAIGN} --robot stretch3 --scenario random --scenes 100 --trials 1 "
                                      "--select cell --approaches proposed --seed 1 --out out/campaigns/stretch-random-seed1",
                                      "out/campaigns/stretch-random-seed1/summary.json"),
    # And on seeds no rule of the planner was worked out on (clutter seed 3, random rooms seed 2).
    "campaign-hsr-clutter-seed3": (f"{_CAMPAIGN} --scenario clutter --select cell --approaches proposed --trials 5 "
                                   "--seed 3 --out out/campaigns/hsr-clutter-seed3",
                                   "out/campaigns/hsr-clutter-seed3/summary.json"),
    "campaign-hsr-random-seed2": (f"{_CAMPAIGN} --scenario random --scenes 100 --trials 1 --select cell "
                                  "--approaches proposed --seed 2 --out out/campaigns/hsr-random-seed2",
                                  "out/campaigns/hsr-random-seed2/summary.json"),
    "campaign-stretch-clutter-seed3": (f"{_CAMPAIGN} --robot stretch3 --scenario clutter --select cell --approaches proposed "
                                       "--trials 5 --seed 3 --out out/campaigns/stretch-clutter-seed3",
                                       "out/campaigns/stretch-clutter-seed3/summary.json"),
    "campaign-stretch-random-seed2": (f"{_CAMPAIGN} --robot stretch3 --scenario random --scenes 100 --trials 1 "
                                      "--select cell --approaches proposed --seed 2 --out out/campaigns/stretch-random-seed2",
                                      "out/campaigns/stretch-random-seed2/summary.json"),
}


def run_figures(names: list[str] | None = None) -> None:
    """Run each figure's command (:data:`FIGURES`) and keep what it wrote in ``docs/figures/``."""
    import shlex
    import shutil
    import subprocess

    bin_dir = Path(sys.executable).parent
    for name in names or list(FIGURES):
        command, written = FIGURES[name]
        words = shlex.split(command)
        words[0] = str(bin_dir / words[0]) if (bin_dir / words[0]).exists() else words[0]
        print(f"{name}: {command}", flush=True)
        if written is None:
            result = subprocess.run(words, cwd=ROOT, check=True, stdout=subprocess.PIPE, text=True)
            (FIGURE_DIR / f"{name}.json").write_text(result.stdout)
        else:
            subprocess.run(words, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
            shutil.copyfile(ROOT / written, FIGURE_DIR / f"{name}.json")


def on_page_markdown(markdown: str, page, config, files) -> str:  # noqa: ANN001, ARG001 - MkDocs' hook signature
    if CLI_MARKER in markdown:
        markdown = with_cli_reference(markdown)
    markdown = render_figures(markdown)
    return API_MARKER.sub(lambda m: api_blocks(m.group(1)), markdown)


def figure_value(file: str, key: str, fmt: str) -> str:
    """The value at dotted ``key`` of ``docs/figures/<file>.json`` (times ``F`` for a key ending
    in ``*F``: ``planner_s*1e3`` in ms), formatted with ``fmt`` (``_`` stands for a space); a
    true or false value reads ``yes`` or ``no``."""
    if file not in FIGURES:
        raise KeyError(f"figure file {file!r} is not in FIGURES (known: {', '.join(FIGURES)})")
    key, _, factor = key.partition("*")
    value = json.loads((FIGURE_DIR / f"{file}.json").read_text())
    for part in key.split("."):
        value = value[int(part)] if isinstance(value, list) else value[part]
    if factor:
        value = value * float(factor)
    if isinstance(value, bool):
        value = "yes" if value else "no"
    return fmt.replace("_", " ").format(value)


def render_figures(markdown: str) -> str:
    """``markdown`` with every figure's value taken from its file."""
    def one(m: re.Match) -> str:
        value = figure_value(m["file"], m["key"], m["fmt"])
        return f"<!-- figure: {m['file']} {m['key']} {m['fmt']} -->{value}<!-- /figure -->"

    return FIGURE.sub(one, markdown)


def write_figures(pages: list[Path]) -> list[Path]:
    """Rewrite the figures of ``pages`` in place from their files; the pages that changed."""
    changed = []
    for path in pages:
        text = path.read_text()
        new = render_figures(text)
        if new != text:
            path.write_text(new)
            changed.append(path)
    return changed


def pages() -> list[Path]:
    """The pages that may quote figures: the README and every page in docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def with_cli_reference(markdown: str) -> str:
    """``markdown`` with the reference between :data:`CLI_MARKER` and :data:`CLI_END` (or after a
    lone :data:`CLI_MARKER`) regenerated from the Typer app."""
    head, _, rest = markdown.partition(CLI_MARKER)
    _, end, tail = rest.partition(CLI_END)
    return f"{head}{CLI_MARKER}\n\n{cli_reference().strip()}\n\n{CLI_END}{tail if end else chr(10)}"


def cli_reference() -> str:
    import typer
    from typer.cli import get_docs_for_click

    from base_placement.cli.main import command

    cli = command()
    text = get_docs_for_click(obj=cli, ctx=typer.Context(cli), name="base-placement")
    # the page has its title and a "Commands" section: every generated heading goes two levels down
    return "\n".join("##" + line if line.startswith("#") else line for line in text.splitlines())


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


USAGE = """usage: python docs/hooks/generate.py [--run [NAME ...]]

Rewrite every page's figures from docs/figures/ and docs/cli.md's command reference from the CLI.
--run first reruns the commands that write the figure files (all, or the NAMEs), as `make figures` does.
Figure files: {names}"""


if __name__ == "__main__":  # python docs/hooks/generate.py [--run [NAME ...]]: figures, CLI reference
    args = sys.argv[1:]
    if any(a in ("-h", "--help") for a in args):
        print(USAGE.format(names=", ".join(FIGURES)))
        sys.exit(0)
    unknown = [a for a in args[1:] if a not in FIGURES] if args[:1] == ["--run"] else args
    if unknown:
        print(f"unknown argument(s) or figure file(s): {' '.join(unknown)}\n\n{USAGE.format(names=', '.join(FIGURES))}",
              file=sys.stderr)
        sys.exit(2)
    if args[:1] == ["--run"]:
        run_figures(args[1:] or None)
    for changed in write_figures(pages()):
        print(f"updated {changed.relative_to(ROOT)}")
    text = CLI_PAGE.read_text()
    if with_cli_reference(text) != text:
        CLI_PAGE.write_text(with_cli_reference(text))
        print(f"updated {CLI_PAGE.relative_to(ROOT)}")
    sys.exit(0)
