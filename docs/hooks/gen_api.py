"""Write the API reference at build time: one page per public module found under src/spikenav.

Run by the mkdocs-gen-files plugin (mkdocs.yml). The pages follow the package tree as it is, so
a module that moves or appears needs no edit here. Private modules (any part of the dotted name
starting with ``_``) and ``__main__`` are left out; mkdocstrings' griffe reads the source
statically, so modules whose optional extras are missing still get their page.
"""

from pathlib import Path

import mkdocs_gen_files

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = "spikenav"
# The API pages stay out of the search index: with them it is ten times larger, and every page
# a reader opens loads and indexes it again. The guides and design pages name the API.
SEARCH_EXCLUDED = "---\nsearch:\n  exclude: true\n---\n\n"


def _in_regular_packages(path: Path, src: Path) -> bool:
    """Whether every folder from ``src`` down to ``path`` is a package (has ``__init__.py``)."""
    folder = path.parent
    while folder != src:
        if not (folder / "__init__.py").is_file():
            return False  # a namespace folder: griffe does not descend into it from the package
        folder = folder.parent
    return True


def public_modules(src: Path, package: str) -> list[tuple[str, ...]]:
    """Dotted names (as tuples) of every public module and package under ``src/package``."""
    names = []
    for path in sorted((src / package).rglob("*.py")):
        parts = path.relative_to(src).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts):
            continue
        if not _in_regular_packages(path, src):
            continue
        names.append(parts)
    return sorted(names)


def main() -> None:
    nav = mkdocs_gen_files.Nav()
    for parts in public_modules(SRC, PACKAGE):
        page = Path(*parts, "index.md")
        nav[parts] = page.as_posix()
        with mkdocs_gen_files.open(Path("reference", page), "w") as fd:
            fd.write(SEARCH_EXCLUDED + f"::: {'.'.join(parts)}\n")
    with mkdocs_gen_files.open("reference/SUMMARY.md", "w") as nav_file:
        nav_file.writelines(nav.build_literate_nav())


main()
