"""The documentation as a reader meets it: the README is the front door, every link lands, the options
page is the parser's own, and the summary the README shows is what the command prints."""

import importlib.util
import re

from cli import run_app
from conftest import PROJECT

README = PROJECT / "README.md"
DOCS = PROJECT / "docs"


def links(path) -> list[str]:
    return [target for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", path.read_text())
            if not target.startswith(("http://", "https://"))]


def test_the_readme_is_a_front_door():
    text = README.read_text()
    assert len(text.splitlines()) <= 250
    for heading in ("## Quick start", "## What the recording shows", "## Python", "## Known limits",
                    "## Documentation"):
        assert heading in text
    assert "<!-- ci:main -->" in text and "<!-- ci:test -->" in text


def test_every_link_of_the_readme_and_the_docs_lands():
    pages = [README, *sorted(DOCS.glob("*.md"))]
    assert len(pages) >= 8
    checked = 0
    for page in pages:
        for target in links(page):
            assert (page.parent / target).exists(), f"{page.name}: {target} does not exist"
            checked += 1
    assert checked >= 15
    # Every page of docs/ is reachable from the README's index.
    assert {p.name for p in DOCS.glob("*.md")} <= {name.split("/")[-1] for name in links(README)}


def test_the_options_page_is_the_parser_s_own():
    spec = importlib.util.spec_from_file_location("app", PROJECT / "app.py")
    app = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(app)
    flags = {flag for action in app.build_parser()._actions for flag in action.option_strings} - {"-h", "--help"}
    page = (DOCS / "options.md").read_text()
    assert page == app.options_markdown() + "\n", "docs/options.md is stale: python app.py --options-markdown > docs/options.md"
    assert all(f"`{flag}`" in page for flag in flags)


def test_the_summary_the_readme_shows_is_what_the_command_prints(tmp_path):
    text = README.read_text()
    shown = text[text.index("map        maze"):].split("```")[0].splitlines()
    done = run_app("--map", "maze.png", "--out", tmp_path / "maze.rrd")
    assert done.returncode == 0, done.stderr
    printed = done.stdout.splitlines()
    # Everything but the times (which vary from run to run) and where the recording went.
    assert [line for line in printed if not line.startswith(("time", "recording"))] == \
           [line for line in shown if not line.startswith(("time", "recording"))]
    stages = re.findall(r"[a-z]+(?= \d)", printed[-2].split("(", 1)[1])
    assert stages == re.findall(r"[a-z]+(?= \d)", shown[-2].split("(", 1)[1])
