"""Each package declares what its code imports, so `rosdep install` on a full ROS 2 Jazzy
install brings everything the nodes need.

Every ROS package's Python files are read with `ast`; their top-level imports that are neither
the standard library nor the project's own packages are either ROS packages (declared by name)
or third-party modules, mapped to rosdep keys below. A key is accepted only if it is in
tests/data/rosdep_python_keys.txt, the keys checked in ros/rosdistro's rosdep/python.yaml (the
file names the commit), so the test runs offline. Modules python.yaml has no key for are
installed with pip, and the README's install section must say so. process_supervisor is not a
ROS package: its pyproject.toml declares what it imports. An import inside
`try: ... except ImportError` is optional and needs no declaration.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
import xml.etree.ElementTree as ET
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros2_ws' / 'src'
KEYS_FILE = ROOT / 'tests' / 'data' / 'rosdep_python_keys.txt'
README = ROOT / 'README.md'
PYPROJECT = ROOT / 'process_supervisor' / 'pyproject.toml'

# Import name -> rosdep key (rosdep/python.yaml).
ROSDEP_KEYS = {
    'cv2': 'python3-opencv',
    'h5py': 'python3-h5py',
    'joblib': 'python3-joblib',
    'matplotlib': 'python3-matplotlib',
    'numpy': 'python3-numpy',
    'psutil': 'python3-psutil',
    'pybullet': 'python3-pybullet-pip',
    'pytest': 'python3-pytest',
    'scipy': 'python3-scipy',
    'sklearn': 'python3-sklearn',
    'torch': 'python3-pytorch-pip',
    'tqdm': 'python3-tqdm',
    'yaml': 'python3-yaml',
}
# Import name -> PyPI name, for modules python.yaml has no key for.
PIP_ONLY = {
    'foxglove': 'foxglove-sdk',
    'mcap': 'mcap',
    'mcap_ros2': 'mcap-ros2-support',
    'ray': 'ray',
    'rich': 'rich',
    'rosbags': 'rosbags',
}
# Import name -> PyPI name, for process_supervisor's pyproject.toml.
PYPI_NAMES = {**PIP_ONLY, 'psutil': 'psutil', 'numpy': 'numpy', 'yaml': 'pyyaml'}
# ROS 2 packages a Python file may import: in ROS the module has the package's name.
ROS_PACKAGES = frozenset(
    {
        'ament_index_python',
        'builtin_interfaces',
        'geometry_msgs',
        'nav_msgs',
        'rcl_interfaces',
        'rclpy',
        'rosbag2_py',
        'rosgraph_msgs',
        'rosidl_runtime_py',
        'sensor_msgs',
        'std_msgs',
        'std_srvs',
        'tf2_msgs',
        'visualization_msgs',
    }
)
# Build and interface tooling the manifests may name (ROS packages, not imported by Python).
ROS_BUILD_PACKAGES = frozenset(
    {
        'ament_cmake',
        'ament_cmake_python',
        'rosidl_default_generators',
        'rosidl_default_runtime',
    }
)
RUNTIME_TAGS = ('depend', 'exec_depend')
TEST_TAGS = (*RUNTIME_TAGS, 'test_depend')


def ros_packages() -> list[Path]:
    return sorted(p for p in SRC.iterdir() if (p / 'package.xml').is_file())


@cache
def project_modules() -> dict[str, str]:
    """Each importable module of the ROS packages -> the ROS package that installs it."""
    modules = {package.name: package.name for package in ros_packages()}  # interfaces
    modules |= {init.parent.name: init.parent.parent.name for init in SRC.glob('*/*/__init__.py')}
    modules.pop('test', None)
    return modules


@cache
def own_module_names() -> frozenset[str]:
    """Names that need no declaration: process_supervisor and the test support modules."""
    names = {'process_supervisor', 'foothold_testing'}
    for folder in [ROOT / 'tests', ROOT / 'process_supervisor' / 'test', *SRC.glob('*/test')]:
        names |= {p.stem for p in folder.glob('*.py')}
    return frozenset(names)


def _catches_import_error(handler: ast.ExceptHandler) -> bool:
    names = []
    if isinstance(handler.type, ast.Name):
        names = [handler.type.id]
    elif isinstance(handler.type, ast.Tuple):
        names = [e.id for e in handler.type.elts if isinstance(e, ast.Name)]
    return bool({'ImportError', 'ModuleNotFoundError'} & set(names))


def required_imports(source: str, filename: str = '<source>') -> set[str]:
    """Top-level names of every absolute import, except those guarded by `except ImportError`."""
    tree = ast.parse(source, filename)
    optional: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(_catches_import_error(h) for h in node.handlers):
            optional |= {id(inner) for stmt in node.body for inner in ast.walk(stmt)}
    names = set()
    for node in ast.walk(tree):
        if id(node) in optional:
            continue
        if isinstance(node, ast.Import):
            names |= {alias.name.split('.')[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split('.')[0])
    return names


def third_party(names: set[str]) -> set[str]:
    return {n for n in names if n not in sys.stdlib_module_names and n not in own_module_names()}


def external(names: set[str]) -> set[str]:
    """Third-party names that are neither ROS nor project packages."""
    return {n for n in names if n not in ROS_PACKAGES and n not in project_modules()}


def package_imports(package: Path) -> tuple[set[str], set[str]]:
    """(runtime, test) third-party imports of one ROS package; setup.py is build tooling."""
    runtime, tests = set(), set()
    for path in sorted(package.rglob('*.py')):
        if path.name == 'setup.py':
            continue
        names = third_party(required_imports(path.read_text(), str(path)))
        (tests if 'test' in path.relative_to(package).parts else runtime).update(names)
    return runtime, tests


def declared(package: Path, tags: tuple[str, ...]) -> set[str]:
    root = ET.parse(package / 'package.xml').getroot()
    return {el.text.strip() for tag in tags for el in root.iter(tag) if el.text}


@cache
def verified_keys() -> tuple[frozenset[str], frozenset[str]]:
    """(keys present in python.yaml, PyPI names checked to have none) from the checked-in file."""
    lines = [line.strip() for line in KEYS_FILE.read_text().splitlines()]
    lines = [line for line in lines if line and not line.startswith('#')]
    absent = {line[1:] for line in lines if line.startswith('!')}
    return frozenset(set(lines) - {f'!{a}' for a in absent}), frozenset(absent)


def requirement(name: str, needed: set[str], package: str = '') -> str | None:
    """What declaration import `name` lacks among the `needed` names, or None if none."""
    if name in project_modules():
        depend = project_modules()[name]
        return None if depend in (package, *needed) else f'<exec_depend>{depend}</exec_depend>'
    if name in ROS_PACKAGES:
        return None if name in needed else f'<exec_depend>{name}</exec_depend>'
    if name in ROSDEP_KEYS:
        key = ROSDEP_KEYS[name]
        return None if key in needed else f'<exec_depend>{key}</exec_depend>'
    if name in PIP_ONLY:
        return None  # no rosdep key: the README's install section names it
    return f'a row for {name!r} in ROSDEP_KEYS, PIP_ONLY or ROS_PACKAGES of this test'


def missing_declarations(package: Path) -> list[str]:
    runtime, tests = package_imports(package)
    runtime_declared, test_declared = declared(package, RUNTIME_TAGS), declared(package, TEST_TAGS)
    missing = []
    for names, needed, kind in ((runtime, runtime_declared, ''), (tests, test_declared, 'test ')):
        for name in sorted(names):
            if (why := requirement(name, needed, package.name)) is not None:
                missing.append(f'{package.name}: {kind}import {name} needs {why}')
    return missing


def test_the_scan_finds_imports_and_skips_optional_ones() -> None:
    """The collector sees nested and dotted imports and passes over guarded ones."""
    source = (
        'import os\nimport cv2.aruco\nfrom sklearn.svm import SVR\n'
        'def f():\n    import torch\n'
        'try:\n    import onnx\nexcept ImportError:\n    onnx = None\n'
        'from . import sibling\n'
    )
    assert external(third_party(required_imports(source))) == {'cv2', 'sklearn', 'torch'}
    assert {'numpy', 'rclpy', 'pybullet'} <= set().union(*package_imports(SRC / 'foothold_sim'))


def test_a_missing_declaration_is_reported() -> None:
    assert requirement('cv2', set()) == '<exec_depend>python3-opencv</exec_depend>'
    assert requirement('rclpy', set()) == '<exec_depend>rclpy</exec_depend>'
    assert 'ROSDEP_KEYS' in requirement('new_module', set())
    assert requirement('numpy', {'python3-numpy'}) is None
    assert requirement('foothold_msgs_py', set()) == '<exec_depend>foothold_msgs</exec_depend>'
    assert requirement('foothold_msgs_py', set(), 'foothold_msgs') is None


def test_each_package_declares_what_its_code_imports() -> None:
    assert len(ros_packages()) >= 5
    missing = [line for package in ros_packages() for line in missing_declarations(package)]
    assert not missing, 'add to package.xml: ' + '; '.join(missing)


def test_every_declared_dependency_is_a_verified_rosdep_key_or_a_ros_package() -> None:
    present, _ = verified_keys()
    assert set(ROSDEP_KEYS.values()) <= present, set(ROSDEP_KEYS.values()) - present
    known = present | ROS_PACKAGES | ROS_BUILD_PACKAGES | {p.name for p in ros_packages()}
    unknown = [
        f'{package.name}: {key}'
        for package in ros_packages()
        for key in sorted(declared(package, TEST_TAGS))
        if key not in known
    ]
    assert not unknown, f'not checked in rosdep/python.yaml ({KEYS_FILE.name}): {unknown}'


def test_no_package_declares_a_python_key_it_does_not_import() -> None:
    stale = []
    for package in ros_packages():
        used = {ROSDEP_KEYS.get(name) for name in set().union(*package_imports(package))}
        stale += [
            f'{package.name}: {key}'
            for key in sorted(declared(package, TEST_TAGS))
            if key.startswith('python3-') and key not in used
        ]
    assert not stale, f'declared but never imported: {stale}'


def test_modules_without_a_rosdep_key_are_installed_by_the_readme() -> None:
    """python.yaml has no key for these; the README's install section pip-installs them."""
    _, absent = verified_keys()
    assert set(PIP_ONLY.values()) <= absent, set(PIP_ONLY.values()) - absent
    pip_lines = [line for line in README.read_text().splitlines() if 'pip install' in line]
    words = re.findall(r'[A-Za-z0-9_.\-\[\]=<>]+', ' '.join(pip_lines))
    named = {re.split(r'[=<>\[]', word, maxsplit=1)[0] for word in words}
    used = {
        PIP_ONLY[name]
        for package in ros_packages()
        for name in set().union(*package_imports(package))
        if name in PIP_ONLY
    }
    assert used, 'expected at least mcap'
    missing = sorted(used - named)
    assert not missing, f'name these in a `pip install` line of the README: {missing}'


def test_process_supervisor_declares_its_imports_in_pyproject() -> None:
    project = tomllib.loads(PYPROJECT.read_text())['project']
    specs = list(project.get('dependencies', []))
    specs += [s for extra in project.get('optional-dependencies', {}).values() for s in extra]
    names = {re.split(r'[<>=!~\[; ]', spec, maxsplit=1)[0].lower() for spec in specs}
    package = ROOT / 'process_supervisor' / 'process_supervisor'
    imports = set().union(
        *(third_party(required_imports(p.read_text(), str(p))) for p in package.rglob('*.py'))
    )
    assert 'psutil' in imports
    missing = sorted(
        f'{name} ({PYPI_NAMES.get(name, "?")})'
        for name in imports
        if name in external({name}) and PYPI_NAMES.get(name, name) not in names
    )
    assert not missing, f'add to process_supervisor/pyproject.toml: {missing}'
