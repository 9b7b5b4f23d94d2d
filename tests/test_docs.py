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


def test_ci_runs_the_readmes_test_command_and_pytest_forces_no_workers(root):
    """.ci/run's last line is the README's test command, which passes -n 2 itself:
    pyproject's addopts forces no -n (the fast suite runs in one process)."""
    command = (root / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert "pytest -n 2" in command, command
    assert command in (root / "README.md").read_text().splitlines(), f"README.md's test command is not {command!r}"
    addopts = re.search(r'^addopts = "([^"]*)"', (root / "pyproject.toml").read_text(), re.M).group(1)
    assert not re.search(r"(^|\s)(-n|--numprocesses)\b", addopts), addopts
