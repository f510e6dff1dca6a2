"""One home per name: the product never imports test support, and no module or class name
is used twice across the product packages (a reader who finds `features.py` finds one)."""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TEST_SUPPORT = 'foothold_testing'
# One errors.py per package is the house rule; every package has an __init__.py.
SHARED_BY_DESIGN = {'__init__.py', 'errors.py'}


def product_packages() -> list[Path]:
    """The importable product packages: each ROS package's Python package and the supervisor."""
    packages = [ROOT / 'process_supervisor' / 'process_supervisor']
    for package_dir in sorted((ROOT / 'ros2_ws' / 'src').iterdir()):
        packages += [
            init.parent for init in package_dir.glob('*/__init__.py') if init.parent.name != 'test'
        ]
    return packages


def product_modules() -> list[Path]:
    return [path for package in product_packages() for path in sorted(package.rglob('*.py'))]


def imported_names(path: Path) -> set[str]:
    """Every module name `path` imports, at the top or inside functions."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_the_product_packages_are_found() -> None:
    names = {package.name for package in product_packages()}
    assert {'foothold_learning', 'foothold_sim', 'process_supervisor'} <= names, names
    assert len(product_modules()) > 100


def test_no_product_module_imports_test_support() -> None:
    offenders = [
        f'{path.relative_to(ROOT)} imports {name}'
        for path in product_modules()
        for name in sorted(imported_names(path))
        if name.split('.')[0] == TEST_SUPPORT
    ]
    assert not offenders, f'move the helper into the product or the use into tests: {offenders}'


def test_no_two_product_modules_share_a_name() -> None:
    homes: dict[str, list[str]] = defaultdict(list)
    for path in product_modules():
        if path.name not in SHARED_BY_DESIGN:
            homes[path.name].append(str(path.relative_to(ROOT)))
    shared = {name: paths for name, paths in homes.items() if len(paths) > 1}
    assert not shared, f'rename one of each: {shared}'


def test_no_two_product_classes_share_a_name() -> None:
    homes: dict[str, list[str]] = defaultdict(list)
    for path in product_modules():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ClassDef):
                homes[node.name].append(str(path.relative_to(ROOT)))
    shared = {name: paths for name, paths in homes.items() if len(paths) > 1}
    assert not shared, f'rename one of each: {shared}'


def suite_modules() -> list[Path]:
    """Every test module of the suite (pytest.ini testpaths)."""
    folders = [ROOT / 'tests', ROOT / 'process_supervisor' / 'test']
    folders += sorted((ROOT / 'ros2_ws' / 'src').glob('*/test'))
    return [path for folder in folders for path in sorted(folder.glob('test_*.py'))]


def test_no_test_module_imports_another() -> None:
    """Shared helpers live in test support (tests/foothold_testing), not in a test module."""
    offenders = [
        f'{path.relative_to(ROOT)} imports {name}'
        for path in suite_modules()
        for name in sorted(imported_names(path))
        if name.split('.')[0].startswith('test_')
    ]
    assert len(suite_modules()) > 50
    assert not offenders, f'move the helper into {TEST_SUPPORT}: {offenders}'
