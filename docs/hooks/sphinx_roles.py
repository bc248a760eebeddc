"""A griffe extension: Sphinx markup in docstrings becomes what the site renders.

The docstrings are numpydoc and name objects with Sphinx roles (``:class:`~spikenav.x.Y```,
``:func:``, ``:meth:``, ``:mod:``, ``:attr:``, ``:data:``). Markdown does not know them, so
before mkdocstrings renders a docstring each role becomes an *optional* autorefs link: a link
where the target has a page, inline code where it has none (a private helper), never a warning
and never the raw role. ``~`` keeps only the last name as the title, as in Sphinx; a name
without the package prefix is looked up from the docstring's module.

Doctest lines (``>>>``) outside a numpydoc Examples section (where griffe already reads them
as code) are fenced as ``pycon`` code, so their output is not read as Markdown.
"""

import re

import griffe

ROLE = re.compile(
    r":(?:py:)?(?P<role>class|func|meth|mod|attr|data|obj|exc|const):`(?P<target>[^`]+)`"
)


def _reference(match: re.Match, module: str) -> str:
    target = match["target"].strip()
    title = None
    explicit = re.fullmatch(r"(?P<title>.+?)\s*<(?P<target>[^>]+)>", target)
    if explicit:  # :func:`title <a.b.c>`
        title, target = explicit["title"], explicit["target"]
    short = target.startswith("~")
    target = target.lstrip("~.").removesuffix("()")
    if title is None:
        title = target.rsplit(".", 1)[-1] if short else target
        if match["role"] in ("func", "meth"):
            title += "()"
    identifier = target if target.split(".")[0] == module.split(".")[0] else f"{module}.{target}"
    return f'<autoref identifier="{identifier}" optional><code>{title}</code></autoref>'


def convert_roles(text: str, module: str) -> str:
    """``text`` with every Sphinx role replaced by an optional autorefs link (inline code)."""
    return ROLE.sub(lambda m: _reference(m, module), text)


EXAMPLES = {"examples", "example"}


def fence_doctests(text: str) -> str:
    """``text`` with each run of doctest lines outside an Examples section fenced as code."""
    lines, out, i = text.splitlines(), [], 0
    section, in_fence = "", False
    while i < len(lines):
        line, stripped = lines[i], lines[i].strip()
        if stripped.startswith("```"):
            in_fence = not in_fence
        elif i + 1 < len(lines) and stripped and set(lines[i + 1].strip()) == {"-"}:
            section = stripped.lower()
        elif stripped.startswith(">>>") and not in_fence and section not in EXAMPLES:
            indent = line[: len(line) - len(line.lstrip())]
            out.append(f"{indent}```pycon")
            while i < len(lines) and lines[i].strip():
                out.append(lines[i])
                i += 1
            out.append(f"{indent}```")
            continue
        out.append(line)
        i += 1
    return "\n".join(out)


class SphinxRoles(griffe.Extension):
    """Rewrite each loaded object's docstring (see the module docstring)."""

    def on_object(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            module = obj.path if obj.is_module else obj.module.path
            obj.docstring.value = fence_doctests(convert_roles(obj.docstring.value, module))
