"""The import rules of docs/architecture.md ("Packages and what each may import"), enforced.

Each rule is checked twice: statically, by walking every import statement of every module of
a package (ast, so imports inside functions count too), and at run time for the offboard node,
whose process must not load the simulated vehicle.
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PROJECT = ("mavcore", "sitl_plant", "offboard", "gcs_cli", "studies", "benchmarks")

# package -> the project's packages it must never import
FORBIDDEN = {
    "mavcore": {"sitl_plant", "offboard", "gcs_cli", "studies", "benchmarks"},
    "sitl_plant": {"offboard", "gcs_cli", "studies", "benchmarks"},
    "offboard": {"sitl_plant", "gcs_cli", "studies", "benchmarks"},
    "gcs_cli": {"sitl_plant", "studies", "benchmarks"},
}
# the pure part of the core: no MAVLink, no sockets, no processes
PURE = "mavcore.model"
PURE_FORBIDDEN = {"pymavlink", "socket", "subprocess", "select", "mavcore.link",
                  "mavcore.fastcodec", "mavcore.wire", "mavcore.process", "mavcore.spawn",
                  "mavcore.params", "mavcore.px4_mode", "mavcore.geo"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Absolute names of every module path imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    me = _module_name(path).split(".")
    package = me if path.name == "__init__.py" else me[:-1]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out.update(f"{mod}.{alias.name}" for alias in node.names)
    return out


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package.replace(".", "/")).rglob("*.py"))


def _violations(package: str, forbidden: set[str]) -> list[str]:
    bad = []
    for path in _modules(package):
        for name in sorted(_imports(path)):
            if any(name == f or name.startswith(f + ".") for f in forbidden):
                bad.append(f"{path.relative_to(ROOT)} imports {name}")
    return bad


def test_the_walk_sees_every_package_and_finds_imports():
    """The rules below would pass vacuously on an empty walk: prove the walk reads real code."""
    for package in FORBIDDEN:
        assert len(_modules(package)) >= 5, package
    seen = set().union(*(_imports(p) for p in _modules("offboard")))
    assert "mavcore.link" in seen and "offboard.controllers" in seen
    # and that a forbidden import would be caught
    assert _violations("studies", {"sitl_plant"}), "studies import the plant: the walk must see it"


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_only_what_it_may(package):
    assert _violations(package, FORBIDDEN[package]) == []


def test_the_pure_core_does_no_io():
    assert _violations(PURE, PURE_FORBIDDEN) == []


def test_every_python_package_is_covered_by_a_rule():
    """A new top-level package must be placed in the rules (or in studies/benchmarks/tests)."""
    tops = {p.parent.name for p in ROOT.glob("*/__init__.py")}
    assert tops <= set(PROJECT) | {"tests"}, tops - set(PROJECT)


def _loaded_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return set(out.stdout.split())


def test_offboard_node_process_loads_no_plant_module():
    loaded = _loaded_after("import offboard.node, offboard.cli")
    assert "offboard.node" in loaded and "mavcore.link" in loaded
    assert sorted(m for m in loaded if m.split(".")[0] in ("sitl_plant", "studies")) == []


def test_gcs_process_loads_no_plant_module():
    loaded = _loaded_after("import gcs_cli.cli; gcs_cli.cli.build_parser()")
    assert "gcs_cli.cli" in loaded
    assert sorted(m for m in loaded if m.split(".")[0] in ("sitl_plant", "studies")) == []


def test_trajectories_and_model_import_without_pymavlink():
    code = ("import sys; sys.modules['pymavlink'] = None; "
            "import mavcore.model.trajectories, mavcore.model.airframe, mavcore.model.rotation")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
