"""Every shell command and Python snippet in the README and in docs/ runs as the page says.

The pages are read with Sybil (``sybil.parsers.markdown``):

* each ```` ```python ```` block runs, in order, in one namespace per page, from the repository
  root (the snippets load ``examples/dining_room/...``);
* each ```` ```sh ```` block runs with ``bash -e`` in a scratch copy of the repository (its
  top-level entries linked, ``shared/`` beside it when the checkout has it; a block that runs
  ``make`` from the repository root itself), with ``.venv/bin`` first on ``PATH``; it must exit 0;
* a block after ``<!-- docs-check: long -->`` takes minutes: it runs only under
  ``make docs-check`` (``DOCS_CHECK=long``), and otherwise its commands are checked as below;
* a block after ``<!-- docs-check: synopsis -->`` is a usage summary (``[--flag VALUE]``
  placeholders): every ``base-placement`` command in it must exist with every option it names,
  and every ``make`` target must be in the Makefile; inline ``base-placement ...`` and
  ``make ...`` code spans in the prose are checked the same way.

A ```` ```sh ```` block with neither marker must run as it stands: placeholders in it fail.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sybil_markdown = pytest.importorskip("sybil.parsers.markdown")
from sybil import Document  # noqa: E402 - after the importorskip above

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))]
MARKER = re.compile(r"<!--\s*docs-check:\s*(long|synopsis)\s*-->\s*$")
LONG = os.environ.get("DOCS_CHECK") == "long"


def _shell(example) -> None:  # noqa: ANN001 - a Sybil example; the evaluator is set per test below
    raise AssertionError("shell blocks are run by test_shell_block")


def _documents() -> dict[str, Document]:
    parsers = [sybil_markdown.PythonCodeBlockParser(),
               sybil_markdown.CodeBlockParser(language="sh", evaluator=_shell)]
    return {page: Document.parse(str(ROOT / page), *parsers) for page in PAGES}


DOCUMENTS = _documents()


#: Blocks on pages whose authors are rewriting them as this test lands, by page and the start of
#: the block's first line: the kind their marker will give them. A marker on the page wins over
#: an entry here, so an entry can be dropped once its page carries the marker.
PENDING = {
    "docs/gestures.md": {"base-placement gesture --image F": "synopsis"},
    "docs/ros.md": {".venv/bin/python -m base_placement.benchmark.tf_bench": "long",
                    "ROS_MASTER_URI=": "synopsis", "base-placement ros2 node": "synopsis"},
}


def _marker(example) -> str | None:  # noqa: ANN001
    before = example.document.text[: example.region.start].rstrip().splitlines()
    match = MARKER.search(before[-1]) if before else None
    return match.group(1) if match else None


def _pending(example) -> str | None:  # noqa: ANN001
    page = str(Path(example.path).relative_to(ROOT))
    first = example.parsed.lstrip()
    return next((kind for start, kind in PENDING.get(page, {}).items() if first.startswith(start)), None)


def _kind(example) -> str:  # noqa: ANN001
    """``run``, ``long`` or ``synopsis``: the marker on the last non-blank line before the block."""
    return _marker(example) or _pending(example) or "run"


def _examples(language: str) -> list:
    found = []
    for page, document in DOCUMENTS.items():
        for example in document.examples():
            is_python = example.region.evaluator is not _shell
            if is_python == (language == "python"):
                found.append(pytest.param(example, id=f"{page}:{example.line}"))
    return found


def _commands(source: str) -> list[str]:
    """The command lines of a shell block: continuations joined, comments and blanks dropped."""
    joined = re.sub(r"\\\n\s*", " ", source)
    lines = [re.sub(r"(^|\s)#.*$", "", line).strip() for line in joined.splitlines()]
    return [line for line in lines if line]


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory) -> Path:
    """A scratch copy of the repository: ``docs/`` and ``examples/`` copied (commands write into
    them), its other top-level entries linked (``out/`` left out, so commands write their own),
    ``shared/`` linked beside it when the checkout has it."""
    top = tmp_path_factory.mktemp("docs")
    repo = top / "repo"
    repo.mkdir()
    for entry in ROOT.iterdir():
        if entry.name in {"docs", "examples"}:  # commands write into these: copies, not the repository's
            shutil.copytree(entry, repo / entry.name, symlinks=True)
        elif entry.name not in {"out", "site", "dist", "build"}:
            (repo / entry.name).symlink_to(entry)
    if (ROOT.parent / "shared").is_dir():
        (top / "shared").symlink_to(ROOT.parent / "shared")
    return repo


@pytest.mark.parametrize("example", _examples("python"))
def test_python_snippet(example, monkeypatch):
    monkeypatch.chdir(ROOT)
    if _kind(example) == "long" and not LONG:
        pytest.skip("long-running: make docs-check runs it")
    example.evaluate()


_RAN: set[str] = set()


@pytest.mark.parametrize("example", _examples("sh"))
def test_shell_block(example, sandbox):
    kind = _kind(example)
    commands = _commands(example.parsed)
    assert commands, "an empty shell block"
    if kind == "synopsis" or (kind == "long" and not LONG):
        for line in commands:
            _check_names(line)
        return
    if example.parsed in _RAN:  # the same block on several pages (the two commands) runs once
        return
    _RAN.add(example.parsed)
    env = {**os.environ, "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ["PATH"]]),
           "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    env.pop("DOCS_CHECK", None)  # `make test` inside a long block runs the suite's own checks only
    # make sets up .venv where it runs (pip rewrites its scripts): a block that runs make runs
    # from the repository root, as the page says; every other block in the scratch copy
    cwd = ROOT if any(c.split()[0] == "make" for c in commands) else sandbox
    proc = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", example.parsed], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=3600 if LONG else 300)
    assert proc.returncode == 0, f"{commands}\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"


# -- names: every command, option and make target a page mentions exists --------------------------

def _tree():  # noqa: ANN202
    from base_placement.cli.main import command

    return command()


def _make_targets() -> set[str]:
    text = (ROOT / "Makefile").read_text()
    return set(re.findall(r"^([\w.-]+)\s*:(?!=)", text, flags=re.M))


def _check_names(line: str) -> None:
    """The ``base-placement`` or ``make`` command in ``line`` (after any ``VAR=value``) exists,
    with every option it names; other programs (``ros2 run``, ``.venv/bin/python``) are not ours."""
    words = line.replace("[", " ").replace("]", " ").replace("|", " ").split()
    while words and re.fullmatch(r"[A-Z_]+=\S*", words[0]):
        words = words[1:]
    if not words:
        return
    program = words[0].rsplit("/", 1)[-1]
    if program == "make":
        targets = [w for w in words[1:] if not w.startswith("-") and "=" not in w]
        missing = [t for t in targets if t not in _make_targets()]
        assert not missing, f"{line}: no make target {missing}"
        return
    if program != "base-placement":
        return
    cmd, path = _tree(), ["base-placement"]
    rest = words[1:]
    while rest and getattr(cmd, "commands", None) and rest[0] in cmd.commands:
        cmd = cmd.commands[rest[0]]
        path.append(rest.pop(0))
    if getattr(cmd, "commands", None) and rest and not rest[0].startswith("-"):
        raise AssertionError(f"{line}: {' '.join(path)} has no command {rest[0]!r}")
    names = {o for p in cmd.params for o in (*getattr(p, "opts", ()), *getattr(p, "secondary_opts", ()))}
    names |= {"--help"}
    for word in rest:
        if word in {"--", "--ros-args"}:
            break  # what follows is the ROS's, not ours
        if word.startswith("--"):
            flag = re.split(r"[=,]", word, maxsplit=1)[0]
            assert flag in names, f"{line}: {' '.join(path)} has no option {flag}"


def _inline_commands() -> list:
    found = []
    for page in PAGES:
        text = (ROOT / page).read_text()
        text = re.sub(r"```.*?```", "", text, flags=re.S)  # the blocks are checked above
        for span in re.findall(r"`((?:\.venv/bin/)?(?:base-placement|make) [^`]+)`", text):
            found.append(pytest.param(span, id=f"{page}:{span[:60]}"))
    return found


@pytest.mark.parametrize("span", _inline_commands())
def test_inline_command_names_exist(span):
    for part in re.split(r"\s*(?:&&|;)\s*", span):
        _check_names(part)


def test_the_names_check_fails_on_a_wrong_name():
    with pytest.raises(AssertionError, match="has no option --no-such-flag"):
        _check_names("base-placement plan --map M.yaml --no-such-flag")
    with pytest.raises(AssertionError, match="has no command"):
        _check_names("base-placement sim no-such-command")
    with pytest.raises(AssertionError, match="no make target"):
        _check_names("make no-such-target")
    _check_names("MUJOCO_GL=egl base-placement demo --cell 0 3 --json")


def test_every_page_is_read_and_blocks_are_found():
    assert len(PAGES) >= 12
    assert len(_examples("python")) >= 2 and len(_examples("sh")) >= 4


def test_getting_started_lists_every_file_the_demo_writes():
    written = set(re.findall(r'out / "([\w.-]+\.png)"', (ROOT / "src/base_placement/sim/workflow.py").read_text()))
    assert len(written) >= 5
    page = (ROOT / "docs" / "getting-started.md").read_text()
    assert [name for name in sorted(written) if f"`{name}`" not in page] == []
