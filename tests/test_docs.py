"""The README and the user guide say what is true: their commands and code run as printed,
their quick tables are what a fresh run measures, every table names the command that
wrote it.
"""

import contextlib
import re
import shlex
import sys
import warnings
from pathlib import Path

import pytest

from pinadapt.cli import main

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"
README = (ROOT / "README.md").read_text()
sys.path.insert(0, str(ROOT / "benchmarks"))
import tables  # noqa: E402


def pages() -> list[Path]:
    return sorted(DOCS.glob("*.md")) + sorted((DOCS / "guide").glob("*.md"))


def code_blocks(text: str, language: str = "") -> list[str]:
    """The fenced blocks of ``text`` in ``language`` ("" for unnamed), and its 4-space
    indented blocks when ``language`` is "".
    """
    fenced = re.findall(rf"^```{language}\n(.*?)^```", text, re.S | re.M)
    if language:
        return fenced
    indented = re.findall(r"(?:^\n)((?:^    \S.*\n)+)", text, re.M)
    return fenced + [re.sub(r"^    ", "", block, flags=re.M) for block in indented]


def test_readme_is_a_short_front_door():
    assert len(README.encode()) <= 12 * 1024
    first_screen = "\n".join(README.splitlines()[:45])
    assert "pip install" in first_screen and "pinadapt run --robot" in first_screen
    assert "make demo" in first_screen and "make test" in first_screen
    makefile = (ROOT / "Makefile").read_text()
    assert "\ndemo:" in makefile and "\ntest:" in makefile


def test_make_demo_installs_the_core_package_only():
    makefile = (ROOT / "Makefile").read_text()
    demo = re.search(r"^demo: (.*)$", makefile, re.M).group(1).split()
    assert demo == ["$(CORE)"]
    recipe = re.search(r"^\$\(CORE\):.*\n((?:\t.*\n)+)", makefile, re.M).group(1)
    assert "pip install" in recipe and "[" not in recipe  # no extras, no compiled period
    assert "pinadapt reproduce --out results" in makefile


def test_readme_commands_run_as_printed(tmp_path, monkeypatch, capsys):
    """Every ``pinadapt`` command of the README, in a new folder: first the one that writes
    the log the others read.
    """
    commands = [
        line.split("#")[0].strip()
        for block in code_blocks(README)
        for line in block.splitlines()
        if line.startswith("pinadapt ")
    ]
    commands += [
        c.replace("\n", " ") for c in re.findall(r"`(pinadapt run [^`]*--log[^`]*)`", README)
    ]
    commands.sort(key=lambda c: "--log" not in c or not c.startswith("pinadapt run"))
    assert len(commands) == 4 and any(c.startswith("pinadapt identify") for c in commands)
    monkeypatch.chdir(tmp_path)
    for command in commands:
        argv = shlex.split(re.sub(r"\s+", " ", command))[1:]
        with _quiet():
            assert main(argv) == 0, command
    assert (tmp_path / "results" / "metrics.json").exists()
    assert (tmp_path / "ident" / "identified.urdf").exists()


@contextlib.contextmanager
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize(
    "page", [ROOT / "README.md", *pages()], ids=lambda p: str(p.relative_to(ROOT))
)
def test_python_blocks_run_as_printed(page, tmp_path, monkeypatch):
    blocks = code_blocks(page.read_text(), "python")
    if "viz.export_html" in "".join(blocks):
        pytest.importorskip("meshcat")
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        with _quiet():
            exec(compile(block, str(page), "exec"), {})


def test_every_table_of_the_guide_is_included_and_names_its_command():
    included = set()
    for page in pages():
        for name in re.findall(r"```\{include\} (?:\.\./)?tables/([\w-]+)\.md", page.read_text()):
            included.add(name)
            assert (DOCS / "tables" / f"{name}.md").exists(), (page, name)
    stored = {path.stem for path in (DOCS / "tables").glob("*.md")}
    assert included == stored
    assert set(tables.QUICK) <= stored
    for name in stored:
        last = (DOCS / "tables" / f"{name}.md").read_text().strip().splitlines()[-1]
        assert re.fullmatch(r"\*Written by `[^`]+` at commit \w+.*, \d{4}-\d\d-\d\d\.\*", last), (
            name
        )


@pytest.mark.parametrize("name", ["table5", "margins", "paper-friction"])
def test_quick_tables_are_what_a_fresh_run_measures(name):
    quick = tables.QUICK[name]
    stored = (DOCS / "tables" / f"{name}.md").read_text()
    assert tables.drifted(stored, quick.make(), quick.rel) == []


def test_a_drifted_number_is_named_and_rounding_is_not_drift():
    stored = (DOCS / "tables" / "table5.md").read_text()
    assert tables.drifted(stored, stored, 1e-3) == []
    assert "0.003215" in stored
    rounded = stored.replace("0.003215", "0.0032154")  # within half a unit of the last digit
    assert tables.drifted(stored, rounded, 0.0) == []
    moved = stored.replace("0.003215", "0.003250")  # 1 % off
    problems = tables.drifted(stored, moved, 1e-3)
    assert len(problems) == 1 and "0.003215 is now 0.003250" in problems[0]
    assert "max abs error" in problems[0]
    worded = stored.replace("| 1 | 0.003215", "| 1 | diverged")
    assert "is now 'diverged'" in tables.drifted(stored, worded, 1e-3)[0]
    shorter = "\n".join(line for line in stored.splitlines() if "RMS error" not in line)
    assert tables.drifted(stored, shorter, 1e-3) == ["8 rows stored, 6 measured"]


def test_citation_file_names_this_version_and_the_paper():
    import pinadapt

    text = (ROOT / "CITATION.cff").read_text()
    assert re.search(rf'^version: "{re.escape(pinadapt.__version__)}"$', text, re.M)
    for fact in ('issn: "1943-023X"', "volume: 1", "issue: 2", "start: 46", "end: 61"):
        assert fact in text
    assert "1943-023X" in README and "46-61" in README


def test_the_paper_notes_the_code_cites_are_in_the_repository():
    for path in (ROOT / "src").rglob("*.py"):
        assert "PAPER-NOTES" not in path.read_text(), path
    for path in (ROOT / "notebooks").glob("*.ipynb"):
        assert "PAPER-NOTES" not in path.read_text(), path
