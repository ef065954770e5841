"""The documentation stays true: README.md is short, its Python example and its quick-start run, every
relative link of README.md and docs/*.md points at a file (and heading) of the repository, and the
generated number tables are what docs/generate.py makes of the committed benchmarks/results/*.json."""
import importlib.util
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCUMENTS = [README, ROOT / "benchmarks" / "peers" / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
README_LIMIT = 15_000          # characters: the front door is read in five minutes
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def _generator():
    spec = importlib.util.spec_from_file_location("docs_generate", ROOT / "docs" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _section(text: str, heading: str) -> str:
    start = text.index(f"\n## {heading}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else len(text)]


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.DOTALL)
    return {_slug(m.group(1)) for m in re.finditer(r"^#+ (.+)$", text, flags=re.MULTILINE)}


def test_readme_is_short():
    size = len(README.read_text())
    assert size <= README_LIMIT, f"README.md has {size} characters (limit {README_LIMIT}): move detail to docs/"


@pytest.mark.parametrize("doc", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_links_resolve_inside_the_repository(doc):
    text = re.sub(r"```.*?```", "", doc.read_text(), flags=re.DOTALL)
    for target in LINK.findall(text):
        assert "://" not in target and not target.startswith(("/", "mailto:")), \
            f"{doc.name}: {target} leaves the repository"
        file_part, _, anchor = target.partition("#")
        path = (doc.parent / file_part).resolve() if file_part else doc
        assert path.is_relative_to(ROOT), f"{doc.name}: {target} points outside the repository"
        assert path.exists(), f"{doc.name}: {target} does not exist"
        if anchor:
            assert anchor in _anchors(path), f"{doc.name}: no heading #{anchor} in {path.name}"


def test_generated_tables_are_up_to_date():
    generate = _generator()
    stale = [str(p.relative_to(ROOT)) for p in generate.documents() if generate.render(p.read_text()) != p.read_text()]
    assert not stale, f"run `python docs/generate.py`: stale tables in {stale}"


def test_every_generated_table_is_in_the_docs():
    generate = _generator()
    used = set()
    for path in generate.documents():
        used |= {m.group("name") for m in generate.BLOCK.finditer(path.read_text())}
    assert used == set(generate.BLOCKS)


def test_the_generator_rewrites_only_between_its_markers():
    generate = _generator()
    name = next(iter(generate.BLOCKS))
    text = (f"before\n<!-- BEGIN GENERATED: {name} -->\nstale\n<!-- END GENERATED: {name} -->\nafter\n")
    new = generate.render(text)
    assert new.startswith(f"before\n<!-- BEGIN GENERATED: {name} -->\n")
    assert new.endswith(f"<!-- END GENERATED: {name} -->\nafter\n")
    assert "stale" not in new and generate.BLOCKS[name]() in new
    with pytest.raises(KeyError, match="no_such_table"):
        generate.render("<!-- BEGIN GENERATED: no_such_table -->\n<!-- END GENERATED: no_such_table -->")


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    code = re.search(r"```python\n(.*?)```", _section(README.read_text(), "Python API"), re.DOTALL).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md (Python API)", "exec"), {})
    printed = capsys.readouterr().out
    assert "max F_A =" in printed and "rolling_sliding_point" in printed
    assert (tmp_path / "runs" / "api_example" / "summary.json").is_file()


def _quick_start_argv() -> list[str]:
    commands = re.findall(r"^    (pip install .*)$", _section(README.read_text(), "Quick start"), re.MULTILINE)
    assert commands == ['pip install . && rodsim run scenarios/default.toml --out runs/default --animate',
                        'pip install -e ".[test]" && python -m pytest -q']
    return shlex.split(commands[0].split("&&")[1])[1:]


def _run_in(tmp_path, monkeypatch, argv):
    from rodsim.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    assert main(argv + ["--quiet"]) == 0
    for name in ("curves.png", "animation.gif", "animation.mp4", "history.csv", "shapes.npz", "summary.json"):
        assert (tmp_path / "runs" / "default" / name).is_file(), name


def test_readme_quick_start_run_command_works_on_a_short_path(tmp_path, monkeypatch):
    """The quick start's `rodsim run` command line, shortened by overrides to a few load steps and
    frames (the command as written is the slow test below; CI runs the test command itself)."""
    _run_in(tmp_path, monkeypatch, _quick_start_argv() + ["--set", "loading.steps=25", "--set", "solver.stability=false",
                                                          "--frames", "3"])


@pytest.mark.slow
def test_readme_quick_start_run_command_works(tmp_path, monkeypatch):
    _run_in(tmp_path, monkeypatch, _quick_start_argv())
