"""The README's promises: its python blocks run as written, its links and table of contents resolve, it keeps the
two commands where tools find them, and it stays a front page.

The blocks run in order in one fresh interpreter from the repository's top, with nothing made beforehand: what a
block needs it makes itself (the quickstart records a tiny dataset into a temporary folder).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

TOP = Path(__file__).resolve().parents[1]
README = TOP / "README.md"
PAGES = [README, *sorted((TOP / "docs").glob("*.md"))]
MAIN_JOB = ("bash scripts/setup.sh && .venv/bin/python train_agent.py && .venv/bin/python evaluate.py "
            "--model runs/agent/model.zip --out runs/benchmark")
TESTS = "bash scripts/setup.sh && MUJOCO_GL=osmesa .venv/bin/python -m pytest -q"

FENCE = re.compile(r"^```[^\n]*\n.*?^```[ \t]*$", re.M | re.S)
PYTHON_BLOCK = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)
INLINE_CODE = re.compile(r"`[^`\n]*`")
LINK = re.compile(r"!?\[[^\]\n]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
HEADING = re.compile(r"^(#{1,6})[ \t]+(.+?)[ \t]*#*[ \t]*$", re.M)
TOC_LINE = re.compile(r"^- \[[^\]]+\]\(#([^)]+)\)[ \t]*$", re.M)


def _prose(text: str) -> str:
    """``text`` without fenced blocks and inline code: what a renderer turns into links and headings."""
    return INLINE_CODE.sub("", FENCE.sub("", text))


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but hyphens and underscores dropped, spaces hyphens."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text stays
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    """Every heading anchor of ``path``, with GitHub's -1, -2 ... for repeated headings."""
    seen: dict[str, int] = {}
    out = set()
    for _, title in HEADING.findall(FENCE.sub("", path.read_text(encoding="utf-8"))):
        slug = _slug(title)
        n = seen.get(slug, 0)
        out.add(slug if n == 0 else f"{slug}-{n}")
        seen[slug] = n + 1
    return out


def test_readme_python_blocks_run_in_one_fresh_interpreter(tmp_path):
    blocks = PYTHON_BLOCK.findall(README.read_text(encoding="utf-8"))
    assert blocks, "README.md has no ```python block"
    script = tmp_path / "readme_blocks.py"
    script.write_text("\n\n".join(f"# --- README block {i + 1}\n{b}" for i, b in enumerate(blocks)), encoding="utf-8")
    env = {**os.environ, "TMPDIR": str(tmp_path)}  # the quickstart's temporary folders end with the test's
    env.setdefault("MUJOCO_GL", "osmesa")
    run = subprocess.run([sys.executable, str(script)], cwd=TOP, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, (f"README's python blocks exited with {run.returncode}\n--- stdout\n{run.stdout}\n"
                                 f"--- stderr\n{run.stderr}")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(TOP)))
def test_every_relative_link_resolves(page):
    broken = []
    for target in LINK.findall(_prose(page.read_text(encoding="utf-8"))):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto: ...
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(f"{target}: no {file.relative_to(TOP) if file.is_relative_to(TOP) else file}")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(f"{target}: no heading #{anchor} in {file.relative_to(TOP)}")
    assert not broken, f"{page.relative_to(TOP)}: broken links\n" + "\n".join(broken)


def test_readme_table_of_contents():
    text = README.read_text(encoding="utf-8")
    toc = TOC_LINE.findall(text)
    assert toc, "README.md has no table of contents of '- [Section](#anchor)' lines"
    anchors = _anchors(README)
    assert not (missing := [a for a in toc if a not in anchors]), f"TOC anchors without a heading: {missing}"
    sections = [_slug(t) for level, t in HEADING.findall(FENCE.sub("", text)) if level == "##"]
    assert not (absent := [s for s in sections if s not in toc]), f"sections missing from the TOC: {absent}"


def test_readme_is_a_front_page():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines; the rest belongs in docs/"


@pytest.mark.parametrize(("start", "command"), [("Main job", MAIN_JOB), ("Tests:", TESTS)])
def test_two_commands_where_tools_find_them(start, command):
    lines = README.read_text(encoding="utf-8").splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith(start)]
    assert len(starts) == 1, f"README.md needs exactly one line beginning {start!r}, has {len(starts)}"
    following = [line for line in lines[starts[0] + 1:] if line.strip()]
    assert following and following[0] == "    " + command, (
        f"the line after {start!r} must be its command as one 4-space-indented line: {command}")
    assert len(following) < 2 or not following[1].startswith("    "), f"{start!r}'s command is more than one line"


@pytest.mark.parametrize("page", PAGES,
                         ids=lambda p: str(p.relative_to(TOP)))
def test_hand_over_is_the_word(page):
    """One word for one thing: the robot's event is a hand-over (the code's ``handover``), never a grasp."""
    hits = [f"{n}: {line.strip()}" for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1)
            if re.search(r"\bgrasp", line, re.I)]
    assert not hits, f"{page.relative_to(TOP)} says 'grasp' where it means a hand-over:\n" + "\n".join(hits)
