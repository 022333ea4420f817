"""The project speaks of itself only: no dates, diary words or issue numbers in the source, the benchmarks, the
docs or the README (git keeps the history); every package of the source is a regular package that ships its
types, and no source file is over 400 lines."""

import re
from pathlib import Path

import nogo

ROOT = Path(__file__).resolve().parents[1]
SRC = Path(nogo.__file__).parent
DIARY = re.compile(r"\b20\d\d-\d\d-\d\d\b|\bissues? #?\d+|\bsessions?\b|\btoday\b|\byesterday\b|\buntil 20\d\d",
                   re.IGNORECASE)
"""A date, an issue number, a session or a day."""
CITATION = re.compile(r"BENCHMARKS\.md")
"""The source cites no benchmark table for a figure: a finding that explains a design goes to the docs."""


def texts() -> list[Path]:
    files = [*SRC.rglob("*.py"), *SRC.rglob("*.toml"), ROOT / "README.md",
             *(p for p in (ROOT / "benchmarks").rglob("*") if p.suffix in (".py", ".toml"))]
    docs = ROOT / "docs"
    if docs.is_dir():
        files += [*docs.rglob("*.md")]
    return [f for f in files if f.is_file()]


def test_no_dates_diary_words_or_issue_numbers():
    found = [f"{f.relative_to(ROOT) if f.is_relative_to(ROOT) else f}:{i}: {m.group(0)!r}"
             for f in texts() for i, line in enumerate(f.read_text().splitlines(), 1)
             for m in [DIARY.search(line) or (f.is_relative_to(SRC) and CITATION.search(line))] if m]
    assert not found, "\n".join(found)


def test_the_pattern_finds_what_it_is_for():
    assert CITATION.search("(BENCHMARKS.md)")
    for line in ("measured on 2026-12-21", "as issue 13 asks", "this session's machine", "until 2026 it was",
                 "today's default"):
        assert DIARY.search(line), line
    for line in ("the paper's Fig. 2", "seed 2026", "the step vehicle's 21 steps"):
        assert not DIARY.search(line), line


def test_every_package_is_regular_and_typed():
    for folder in [SRC, *(p for p in SRC.rglob("*") if p.is_dir() and any(p.glob("*.py")))]:
        assert (folder / "__init__.py").is_file(), folder
    assert (SRC / "py.typed").is_file()


def test_the_readme_is_short_and_starts_with_the_commands():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 250, len(lines)
    first_command = next(i for i, line in enumerate(lines) if line.startswith("make "))
    assert first_command < 30, first_command


def test_every_local_link_of_the_readme_and_the_docs_exists():
    for page in [ROOT / "README.md", *(ROOT / "docs").rglob("*.md")]:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), f"{page.relative_to(ROOT)}: {target}"


def test_no_source_file_is_over_400_lines():
    long = {str(p.relative_to(SRC)): n for p in SRC.rglob("*.py") if (n := len(p.read_text().splitlines())) > 400}
    assert not long, long


def test_the_docs_layout_page_holds_the_readmes_layout():
    readme = (ROOT / "README.md").read_text()
    block = readme[readme.index("## Layout"):].split("```")[1]
    assert block in (ROOT / "docs" / "layout.md").read_text()
