"""The codebase's own rules: the layout's layers, no import cycles, every subpackage shipped,
commands that load only what they need, and a product that speaks of the product."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src" / "pickplan"

# The flow, lowest first: a module may import its own stage and the stages before it, never a later one.
LAYERS = (
    "core",
    "scene",
    "database",
    "task",
    "encodings",
    "plan",
    "planners",
    "programs",
    "show",
    "api",
    "sets",
    "batch",
    "cli",
)
CORE = ("errors", "files", "version", "templating", "__init__")  # shared by every stage


def modules() -> dict[str, Path]:
    found = {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC).with_suffix("").parts
        name = ".".join(("pickplan", *parts)).removesuffix(".__init__")
        found[name] = path
    return found


def module_level_imports(path: Path, name: str) -> set[str]:
    """The pickplan modules a module imports when it is loaded (imports inside functions load later)."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    imported = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(
                    package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else [])
                )
            if base.startswith("pickplan"):
                imported.add(base)
                imported.update(f"{base}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            imported.update(a.name for a in node.names if a.name.startswith("pickplan"))
    return imported


def stage(name: str) -> str:
    first = name.split(".")[1] if "." in name else "__init__"
    return "core" if first in CORE else first


def import_graph() -> dict[str, set[str]]:
    mods = modules()
    return {
        name: {m for m in module_level_imports(path, name) if m in mods and m != name} for name, path in mods.items()
    }


def test_no_import_cycles():
    graph = import_graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = path[path.index(nxt) :] + [nxt] if nxt in path else [node, nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])


def test_every_stage_imports_only_itself_and_earlier_stages():
    late = []
    for name, imported in import_graph().items():
        if stage(name) not in LAYERS:
            continue
        for other in imported:
            if (
                stage(other) in LAYERS
                and LAYERS.index(stage(other)) > LAYERS.index(stage(name))
                and stage(name) != "core"
            ):
                late.append(f"{name} imports {other}")
    assert not late, "\n".join(sorted(late))


def test_every_subpackage_ships_in_the_wheel():
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    packages = {".".join(("pickplan", *p.parent.relative_to(SRC).parts)) for p in SRC.rglob("__init__.py")}
    packages |= {"pickplan.database.published"}  # data only: the published database's files
    assert packages - listed == set(), "add to [tool.setuptools] packages in pyproject.toml"


def test_every_subpackage_says_its_job():
    for init in SRC.rglob("__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text()))
        assert doc, f"{init.relative_to(REPO)}: a docstring saying the subpackage's job"


def loaded_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nimport sys\nprint(' '.join(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        check=True,
        cwd=REPO,
    ).stdout.split()
    return {m.split(".")[0] for m in out}


HEAVY = {"pinocchio", "coal", "scipy", "unified_planning", "up_fast_downward", "up_symk", "jinja2", "tqdm"}


def test_the_command_line_loads_no_planning_library_to_start():
    assert HEAVY & loaded_after("import pickplan.cli; pickplan.cli._parser()") == set()
    assert HEAVY & loaded_after("import pickplan") == set()


def test_solving_on_a_file_database_loads_no_robot_model_library(tmp_path):
    """Pinocchio and coal are for building a database, unified-planning for the UP route only."""
    code = (
        "import pickplan\n"
        f"pickplan.solve('{REPO / 'examples' / 'yumi_2parts_published_db.yaml'}')\n"
        f"pickplan.solve('{REPO / 'examples' / 'yumi_2parts.yaml'}')"
    )
    assert {"pinocchio", "coal", "unified_planning"} & loaded_after(code) == set()


# Development history has no place in the product: numbered rounds, reviews, issue goals,
# "used to", a removed document. In the code, a benchmark instance (mode/parts/seed) is no
# reason for a constant either: its comment says why in terms of the problem.
HISTORY = re.compile(
    r"\bsessions? \d|\bsession\b(?!\")|\bthe review\b|\bthe issue\b|\bgoal \d|\bused to\b|"
    r"\bdocs/benchmarks\.md|\btried and dropped\b"
)
INSTANCE_ID = re.compile(r"\b[1-4]/\d{1,2}/\d\b")


def product_files():
    for pattern in (
        "README.md",
        "docs/*.md",
        "src/**/*.py",
        "src/**/*.md",
        "tests/**/*.py",
        "templates/**/*.j2",
        "examples/*",
        "benchmarks/*.py",
        "domains/README.md",
    ):
        yield from REPO.glob(pattern)


def test_no_development_history_in_the_product():
    found = []
    for path in product_files():
        if path.name == "test_house.py":
            continue
        code = path.suffix in (".py", ".j2") and "tests" not in path.parts and "benchmarks" not in path.parts
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if match := HISTORY.search(line) or (code and INSTANCE_ID.search(line)):
                found.append(f"{path.relative_to(REPO)}:{n}: {match.group(0)!r}: {line.strip()[:100]}")
    assert not found, f"{len(found)} lines:\n" + "\n".join(found[:60])


def test_the_planners_doc_lists_every_choice_and_engine():
    from pickplan.planners.fast_downward.configs import CONFIGS
    from pickplan.planners.registry import CHOICES, STRATEGIES

    doc = (REPO / "docs" / "planners.md").read_text()
    rows = [line for line in doc.splitlines() if line.startswith("| ")]
    for choice in CHOICES:
        assert any(row.startswith(f"| {choice.planner} |") and f"`{choice.engine}`" in row for row in rows), choice
    for name in [*STRATEGIES, *CONFIGS]:
        assert any(row.startswith(f"| `{name}` |") for row in rows), f"docs/planners.md: no row for `{name}`"
