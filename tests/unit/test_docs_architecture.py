"""The docs describe the code as it is: every module they name exists, and the architecture's
picture of the wings lists each wing's modules as they are on disk."""
import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).parents[2]
DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]   # not docs/history/: the past


def _named_paths(text: str) -> set[str]:
    return set(re.findall(r"\btisolar/[\w/]+\.py\b", text))


def _named_modules(text: str) -> set[str]:
    """Dotted names in code spans that start with ``tisolar.`` (a module, or a module's attribute)."""
    return {m for span in re.findall(r"`([^`]+)`", text) for m in re.findall(r"(?<![\w.])tisolar(?:\.\w+)+", span)}


def _resolves(dotted: str) -> bool:
    """A module, or an attribute of one (``tisolar.sim.runner.simulate``)."""
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        name = ".".join(parts[:n])
        path = ROOT.joinpath(*parts[:n])
        if path.with_suffix(".py").exists() or (path / "__init__.py").exists():
            if n == len(parts):
                return True
            if n < len(parts) - 1:
                return False            # a module, then more than one name: not a module's attribute
            src = (path.with_suffix(".py") if path.with_suffix(".py").exists() else path / "__init__.py").read_text()
            return re.search(rf"^\s*(def|class)\s+{parts[n]}\b|^{parts[n]}\s*[:=]|\b{parts[n]}\b", src, re.M) is not None
        if importlib.util.find_spec(name.split(".")[0]) is None:
            return False
    return False


def test_every_module_path_the_docs_name_exists():
    missing = [f"{doc.relative_to(ROOT)}: {p}" for doc in DOCS for p in sorted(_named_paths(doc.read_text()))
               if not (ROOT / p).exists()]
    assert not missing, "docs name modules that do not exist: " + "; ".join(missing)


def test_every_dotted_name_the_docs_give_resolves():
    missing = [f"{doc.relative_to(ROOT)}: {m}" for doc in DOCS for m in sorted(_named_modules(doc.read_text()))
               if not _resolves(m)]
    assert not missing, "docs name modules or attributes that do not exist: " + "; ".join(missing)


def _picture_wings(picture: str) -> dict[str, set[str]]:
    """Wing → the module names the picture lists for it (its line and the indented lines after)."""
    named, wing = {}, None
    for line in picture.splitlines():
        m = re.match(r"\s*(io|sim|study|life)/(.*)", line)
        if m:
            wing, rest = m.group(1), m.group(2)
        elif wing and line.startswith(" " * 14):
            rest = line
        else:
            wing = None
            continue
        named.setdefault(wing, set()).update(re.findall(r"\w+", rest))
    return named


def test_the_picture_of_the_wings_lists_their_modules():
    picture = (ROOT / "docs" / "architecture.md").read_text().split("```")[1]
    named = _picture_wings(picture)
    for wing in ("io", "sim", "study", "life"):
        on_disk = {p.stem for p in (ROOT / "tisolar" / wing).glob("*.py") if p.stem != "__init__"} | {
            p.name for p in (ROOT / "tisolar" / wing).iterdir() if p.is_dir() and (p / "__init__.py").exists()}
        assert on_disk <= named.get(wing, set()), f"{wing}/: the picture lacks {sorted(on_disk - named.get(wing, set()))}"


def test_no_doc_points_outside_the_repository():
    outside = [f"{doc.relative_to(ROOT)}: {m}" for doc in DOCS for m in re.findall(r"\.\./shared\S*|DESIGN(?:\.md| §)", doc.read_text())]
    assert not outside, "docs refer to files outside the repository: " + "; ".join(outside)


def test_no_title_carries_an_issue_number():
    titled = [f"{doc.relative_to(ROOT)}: {line}" for doc in DOCS for line in doc.read_text().splitlines()
              if line.startswith("#") and re.search(r"\bissues? \d+", line, re.I)]
    assert not titled, "titles with issue numbers: " + "; ".join(titled)
