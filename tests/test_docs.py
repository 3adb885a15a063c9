"""The repository's docs stand alone: no source, doc or benchmark points outside it."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: Trees and files whose text must not point outside the repository.
ROOTS = ("src", "docs", "benchmarks", "tests", "README.md")
TEXT_SUFFIXES = {".py", ".md", ".txt", ".yaml", ".yml", ".json", ".toml", ".sh", ".cfg"}
#: Names of material that is not part of the repository.
FORBIDDEN = ("NOTES.md", "../shared")


def _text_files() -> list[Path]:
    files = []
    for root in ROOTS:
        path = REPO / root
        candidates = [path] if path.is_file() else sorted(path.rglob("*"))
        files += [f for f in candidates
                  if f.is_file() and f.suffix in TEXT_SUFFIXES and "__pycache__" not in f.parts
                  and f != Path(__file__).resolve()]  # fmt: skip
    return files


def test_no_reference_outside_the_repository():
    found = [
        f"{file.relative_to(REPO)}:{number}: {word}"
        for file in _text_files()
        for number, line in enumerate(file.read_text(encoding="utf-8").splitlines(), 1)
        for word in FORBIDDEN
        if word in line
    ]
    assert not found, "point at docs/equations.md instead:\n" + "\n".join(found)


def test_equations_page_is_linked_from_the_readme():
    assert (REPO / "docs" / "equations.md").is_file()
    assert "docs/equations.md" in (REPO / "README.md").read_text(encoding="utf-8")
