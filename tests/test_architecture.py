"""The house's rules, read off the source: which room may import which (STYLE.md, "The house"),
and that no module of the package outgrows a reader's page count."""

import ast

import pytest
from conftest import PROJECT

PACKAGE = PROJECT / "mnhs_taichi"

# room -> the rooms and libraries it must never import (a room is a sub-package or a top module).
FORBIDDEN = {
    "kernels": {"mnhs_taichi", "rerun", "cv2"},
    "geometry": {"mnhs_taichi.engine", "mnhs_taichi.sim", "mnhs_taichi.exact", "mnhs_taichi.output",
                 "mnhs_taichi.search", "mnhs_taichi.maps", "taichi", "kernels", "rerun"},
    "maps": {"mnhs_taichi.engine", "mnhs_taichi.sim", "mnhs_taichi.exact", "mnhs_taichi.output",
             "mnhs_taichi.search", "mnhs_taichi.sight", "mnhs_taichi.problem", "taichi", "kernels", "rerun"},
    # The search's compiled twin is a kernel; its adapter (search/compiled.py) calls it.
    "search": {"mnhs_taichi.engine", "mnhs_taichi.sim", "mnhs_taichi.exact", "mnhs_taichi.output",
               "mnhs_taichi.maps", "mnhs_taichi.sight", "taichi", "rerun"},
    "engine": {"mnhs_taichi.sim", "mnhs_taichi.exact", "mnhs_taichi.output", "mnhs_taichi.study", "taichi",
               "kernels", "rerun"},
    "exact": {"mnhs_taichi.sim", "mnhs_taichi.output", "mnhs_taichi.study", "rerun"},
    "sim": {"mnhs_taichi.output", "mnhs_taichi.study", "taichi", "kernels", "rerun"},
    "problem": {"mnhs_taichi.engine", "mnhs_taichi.sim", "mnhs_taichi.output", "taichi", "kernels", "rerun"},
}
LARGEST = 300   # lines


def imports(path) -> set[str]:
    """Every module name ``path`` imports, at any depth of the file (lazy imports included)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def room_files(room: str):
    if room == "kernels":
        return sorted((PROJECT / "kernels").glob("*.py"))
    folder = PACKAGE / room
    return sorted(folder.glob("*.py")) if folder.is_dir() else [PACKAGE / f"{room}.py"]


@pytest.mark.parametrize("room", sorted(FORBIDDEN))
def test_no_room_imports_one_it_must_not(room):
    files = room_files(room)
    assert files, room
    broken = []
    for path in files:
        for name in imports(path):
            if any(name == bad or name.startswith(bad + ".") for bad in FORBIDDEN[room]):
                broken.append(f"{path.relative_to(PROJECT)} imports {name}")
    assert not broken, "\n".join(broken)


def test_only_the_start_up_module_and_the_kernels_import_taichi():
    importers = sorted(str(path.relative_to(PROJECT)) for path in PACKAGE.rglob("*.py")
                       if any(name == "taichi" or name.startswith("taichi.") for name in imports(path)))
    assert importers == ["mnhs_taichi/runtime.py"]


def test_no_module_of_the_package_is_over_about_300_lines():
    sizes = {str(path.relative_to(PROJECT)): len(path.read_text().splitlines())
             for path in [*PACKAGE.rglob("*.py"), *(PROJECT / "kernels").glob("*.py")]}
    assert len(sizes) > 40
    assert {name: n for name, n in sizes.items() if n > LARGEST} == {}


def test_every_sub_package_is_installed():
    import tomllib

    listed = set(tomllib.loads((PROJECT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    on_disk = {".".join(init.parent.relative_to(PROJECT).parts) for root in ("mnhs_taichi", "kernels")
               for init in (PROJECT / root).rglob("__init__.py")}
    assert on_disk and on_disk <= listed   # a sub-package missing from the list would be left out of a wheel
    assert {"mnhs_taichi.examples", "mnhs_taichi.examples.scenarios"} <= listed
