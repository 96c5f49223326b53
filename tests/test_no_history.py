"""The tree describes the code as it is; the history is in the git log. No file of the
package, the tests, the docs, the README or verification/ speaks of a work session by
its number, or of an issue as the reference of a bar or a fix."""

import re

from conftest import ROOT

# built from pieces, so that this file does not match itself
HISTORY = re.compile("|".join([r"\bsess" + r"ion\s+\d", r"\bthe\s+iss" + r"ue\b",
                               r"\bthe\s+\w+\s+iss" + r"ue\b"]),
                     re.IGNORECASE)
SUFFIXES = {".py", ".md", ".rst", ".toml", ".txt", ".cfg", ".csv"}


def _files():
    for top in ("fem_hopper", "tests", "docs", "verification", "meshes", "benchmarks"):
        for path in (ROOT / top).rglob("*"):
            if path.suffix in SUFFIXES and "_build" not in path.parts and path.is_file():
                yield path
    yield ROOT / "README.md"


def _matches(pattern):
    """'file:line: text' of every match of ``pattern`` in the tree's files, matched on
    each file's whole text, so that a phrase broken across two lines is found too."""
    found = []
    for p in _files():
        text = p.read_text(errors="replace")
        for m in pattern.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            found.append(f"{p.relative_to(ROOT)}:{line}: {' '.join(m.group().split())}")
    return found


def test_no_file_tells_the_projects_history():
    found = _matches(HISTORY)
    assert not found, "\n".join(found)


def test_a_phrase_broken_across_lines_is_found():
    text = "a bar the\n    iss" + "ue measured"
    assert HISTORY.search(text) and not HISTORY.search("an issue of the journal")


# notes kept beside the repository, which a reader of it does not have (built from
# pieces for the same reason)
OUTSIDE = re.compile("|".join([r"SLICE_" + r"THEORY", r"\.\./sha" + r"red\b",
                               r"ARCHI" + r"TECTURE\.md"]))


def test_no_file_cites_a_file_outside_the_repository():
    found = _matches(OUTSIDE)
    assert not found, "\n".join(found)


def test_the_theory_manual_cites_the_seed_paper_in_full():
    text = " ".join((ROOT / "docs" / "theory.md").read_text().split())
    for part in ("Sielamowicz", "Mróz", ("Analysis of pressure evolution in granular "
                 "materials during filling and discharge of a plane wedge hopper"),
                 "TASK", "2003", "645-659"):
        assert part in text, part
