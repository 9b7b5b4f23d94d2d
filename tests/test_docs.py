"""The README is a user's guide of bounded size (issue 13, item 6): at most
15 KB, and every document it points at exists."""

import re


def test_readme_is_at_most_15_kb_and_its_links_exist(root):
    text = (root / "README.md").read_text()
    assert len(text.encode()) <= 15_000, f"README.md is {len(text.encode())} bytes: move detail to docs/"
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert links, "no links found"
    missing = [link for link in links if not (root / link).exists()]
    assert not missing, missing
    for path in re.findall(r"`((?:configs|docs|examples|studies)/[\w./-]+\.(?:yaml|md|py|json))`", text):
        assert (root / path).exists(), path


#: a markdown link's target (images' too), found in ``_prose``
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _unfenced(text: str) -> str:
    """``text`` without its fenced code blocks."""
    return re.sub(r"^(```|~~~).*?^\1", "", text, flags=re.M | re.S)


def _prose(text: str) -> str:
    """``text`` without code blocks and code spans (their brackets are code, not links)."""
    return re.sub(r"`[^`\n]*`", "", _unfenced(text))


def anchors(text: str) -> set[str]:
    """The anchors GitHub makes of a markdown file's headings (lower case, punctuation
    dropped, spaces to hyphens, repeats numbered), and its explicit ``<a id=…>``/``name=``."""
    made: dict[str, int] = {}
    out = set(re.findall(r"<a\s+(?:id|name)=\"([^\"]+)\"", text))
    for heading in re.findall(r"^#{1,6}\s+(.+?)\s*#*\s*$", _unfenced(text), flags=re.M):
        slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
        n = made.get(slug, 0)
        made[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def test_every_relative_link_in_readme_and_docs_resolves(root):
    """Each relative link of README.md and docs/*.md names a file that exists
    and, with ``#anchor``, a heading (or ``<a id>``) of that file."""
    broken = []
    for doc in [root / "README.md", *sorted((root / "docs").glob("*.md"))]:
        for target in LINK.findall(_prose(doc.read_text())):
            if re.match(r"[a-z][a-z0-9+.-]*:", target):  # https:, mailto: — not a file here
                continue
            path, _, anchor = target.partition("#")
            file = (doc.parent / path).resolve() if path else doc
            where = f"{doc.relative_to(root)}: ({target})"
            if not file.exists():
                broken.append(f"{where}: no {path}")
            elif anchor and file.suffix == ".md" and anchor not in anchors(file.read_text()):
                broken.append(f"{where}: {file.name} has no heading #{anchor}")
    assert not broken, "\n".join(broken)


def test_ci_runs_the_readmes_test_command_and_pytest_forces_no_workers(root):
    """.ci/run's last line is the README's test command, which passes -n 2 itself:
    pyproject's addopts forces no -n (the fast suite runs in one process)."""
    command = (root / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert "pytest -n 2" in command, command
    assert command in (root / "README.md").read_text().splitlines(), f"README.md's test command is not {command!r}"
    addopts = re.search(r'^addopts = "([^"]*)"', (root / "pyproject.toml").read_text(), re.M).group(1)
    assert not re.search(r"(^|\s)(-n|--numprocesses)\b", addopts), addopts
