# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Check the packages as ROS tooling sees them.

package.xml against the code's imports, colcon's test configuration, the entry points and the
launch file. package.xml is read with catkin_pkg (what rosdep and bloom read); the imports
come from an AST scan of the sources, independent of both.
"""

from __future__ import annotations

import ast
import configparser
import importlib.util
import pathlib
import re
import sys
import types

from catkin_pkg.package import parse_package
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = ROOT / 'src' / 'pr_singularity_monitor'
MSGS = ROOT / 'src' / 'pr_msgs'
OWN_MSGS = ROOT / 'src' / 'pr_singularity_monitor_msgs'
CORE = ROOT / 'src' / 'pr_singularity_core'
PACKAGES = sorted(p.parent for p in (ROOT / 'src').glob('*/package.xml'))
LAUNCH = PKG / 'launch' / 'singularity_monitor.launch.py'

# Import name -> rosdep key. '(pip)' marks the keys that resolve to pip only (README lists
# them). mcap has no key of its own: mcap-ros2-support depends on it.
ROSDEP_KEYS = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'rosbags': 'python3-rosbags-pip',             # (pip)
    'pytest': 'python3-pytest',
    'hypothesis': 'python3-hypothesis',
    'selenium': 'python3-selenium',
    'mcap': 'mcap-ros2-support',                  # (pip), via mcap-ros2-support
    'mcap_ros2': 'mcap-ros2-support',             # (pip)
    'catkin_pkg': 'python3-catkin-pkg',
}
PIP_ONLY = {'python3-rosbags-pip', 'mcap-ros2-support'}
ROS_PACKAGES = {
    'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'std_srvs', 'geometry_msgs',
    'sensor_msgs', 'diagnostic_msgs', 'rosgraph_msgs', 'pr_msgs', 'pr_singularity_monitor_msgs',
    'launch', 'launch_ros',
    'ament_index_python', 'ament_flake8', 'ament_pep257', 'pr_singularity_core',
    'ament_copyright', 'ament_cpplint', 'ament_uncrustify', 'ament_cppcheck', 'ament_lint_cmake',
    'ament_xmllint',
}
OWN = {'pr_singularity_monitor'}
RUN_BY_THE_SUITE = {'pr_singularity_core_example', 'ament_cpplint', 'ament_uncrustify',
                    'ament_cppcheck', 'ament_lint_cmake', 'ament_xmllint'}
"""Packages the suite runs a program of without importing them: the example consumer
(test_core_cpp.py) and the linters run as `python -m <linter>.main` (test_lint.py)."""
PLUGINS_OF_THE_INI = {'python3-pytest-xdist': '-n 2'}
"""pytest plugins the suite loads through pytest.ini's addopts, not by an import: key -> the
option of theirs the ini must hold."""
THIS = pathlib.Path(__file__).name


def ini_options(path: pathlib.Path) -> dict[str, str]:
    """Return the [pytest] options of a pytest.ini."""
    parser = configparser.ConfigParser()
    parser.read(path)
    return dict(parser['pytest'])


def top_level_imports(files: list[pathlib.Path]) -> set[str]:
    """
    Return the top-level module names imported anywhere in the files (in functions too).

    Also importlib.import_module('name') and import_module(NAME) with NAME a module-level
    string constant of the same file: the compiled core is imported that way.
    """
    found = set()
    for path in files:
        tree = ast.parse(path.read_text(), filename=str(path))
        constants = {t.id: node.value.value for node in tree.body
                     if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant)
                     and isinstance(node.value.value, str)
                     for t in node.targets if isinstance(t, ast.Name)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                found.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
            elif (isinstance(node, ast.Call) and node.args
                  and getattr(node.func, 'attr', getattr(node.func, 'id', '')) == 'import_module'):
                arg = node.args[0]
                name = (arg.value if isinstance(arg, ast.Constant) else
                        constants.get(arg.id) if isinstance(arg, ast.Name) else None)
                if isinstance(name, str) and not name.startswith('.'):
                    found.add(name.split('.')[0])
    return found


def test_the_import_scan_sees_imports_by_name(tmp_path: pathlib.Path) -> None:
    """The scan finds import_module with a literal and with a module-level constant."""
    sample = tmp_path / 'import_scan_sample.py'
    sample.write_text("import importlib\nMOD = 'alpha_mod'\n\n\ndef f():\n"
                      "    importlib.import_module(MOD)\n    importlib.import_module('beta.x')\n")
    assert {'alpha_mod', 'beta'} <= top_level_imports([sample])


def third_party(names: set[str], local: set[str]) -> set[str]:
    return {n for n in names if n not in sys.stdlib_module_names and n not in OWN | local}


def rosdep_keys(imports: set[str]) -> tuple[set[str], set[str]]:
    """(keys, imports with no known key)."""
    keys, unknown = set(), set()
    for name in imports:
        if name in ROS_PACKAGES:
            keys.add(name)
        elif name in ROSDEP_KEYS:
            keys.add(ROSDEP_KEYS[name])
        else:
            unknown.add(name)
    return keys, unknown


def installed_sources() -> list[pathlib.Path]:
    return sorted((PKG / 'pr_singularity_monitor').rglob('*.py')) + sorted(
        (PKG / 'launch').glob('*.py'))


def test_package_xml_declares_exactly_the_installed_codes_imports() -> None:
    package = parse_package(str(PKG / 'package.xml'))
    package.validate()
    declared = {d.name for d in package.exec_depends + package.build_export_depends}
    keys, unknown = rosdep_keys(third_party(top_level_imports(installed_sources()), set()))
    assert not unknown, f'imports with no rosdep key in ROSDEP_KEYS: {sorted(unknown)}'
    assert keys - declared == set(), 'undeclared in package.xml'
    assert declared - keys == set(), 'declared but never imported'


def test_package_xml_declares_the_suites_imports_as_test_depends() -> None:
    package = parse_package(str(PKG / 'package.xml'))
    tests = sorted((ROOT / 'test').glob('*.py'))
    local = {p.stem for p in tests}
    keys, unknown = rosdep_keys(third_party(top_level_imports(tests), local))
    assert not unknown, f'imports with no rosdep key in ROSDEP_KEYS: {sorted(unknown)}'
    # workspace packages whose installed programs the suite runs (lib/<package>/<program>,
    # found on AMENT_PREFIX_PATH): colcon puts them there only for declared dependencies
    run = {name for name in RUN_BY_THE_SUITE
           if any(f"'{name}'" in p.read_text() for p in tests if p.name != THIS)}
    assert run == RUN_BY_THE_SUITE, 'RUN_BY_THE_SUITE names a package no test runs'
    keys |= run
    addopts = ini_options(ROOT / 'pytest.ini')['addopts']
    plugins = {key for key, option in PLUGINS_OF_THE_INI.items() if option in addopts}
    assert plugins == set(PLUGINS_OF_THE_INI), 'PLUGINS_OF_THE_INI names an option not in use'
    keys |= plugins
    runtime = {d.name for d in package.exec_depends}
    declared = {d.name for d in package.test_depends}
    assert keys - runtime - declared == set(), 'undeclared test dependencies'
    assert declared - keys == set(), 'test_depend never imported by the suite'
    assert declared & runtime == set(), 'a key is both exec_depend and test_depend'


def test_the_scan_catches_an_undeclared_import(tmp_path: pathlib.Path) -> None:
    """The oracle above is not vacuous: a new third-party import is seen, stdlib is not."""
    module = tmp_path / 'new.py'
    module.write_text('import json\n\n\ndef f():\n    import pandas\n'
                      '    from rosbags.x import y\n')
    names = third_party(top_level_imports([module]), set())
    assert names == {'pandas', 'rosbags'}
    keys, unknown = rosdep_keys(names)
    assert keys == {'python3-rosbags-pip'} and unknown == {'pandas'}


def test_pip_only_keys_are_listed_in_the_readme() -> None:
    readme = (ROOT / 'README.md').read_text()
    for key in PIP_ONLY:
        assert key in readme, key


@pytest.mark.parametrize('msgs', [MSGS, OWN_MSGS], ids=['pr_msgs', 'own'])
def test_msg_packages_declare_the_packages_their_interfaces_use(msgs: pathlib.Path) -> None:
    package = parse_package(str(msgs / 'package.xml'))
    package.validate()
    declared = {d.name for d in package.build_depends + package.exec_depends}
    used = set()
    for path in sorted(msgs.glob('msg/*.msg')) + sorted(msgs.glob('srv/*.srv')):
        for line in path.read_text().splitlines():
            field = line.split('#', 1)[0].split()
            if field and '/' in field[0]:
                used.add(field[0].split('/')[0])
    cmake = (msgs / 'CMakeLists.txt').read_text()
    found = set(re.findall(r'find_package\((\w+) REQUIRED\)', cmake))
    buildtools = {d.name for d in package.buildtool_depends}
    assert used and used - {package.name} <= declared
    assert found - {'ament_cmake'} <= declared | buildtools
    assert 'rosidl_default_runtime' in {d.name for d in package.exec_depends}


@pytest.mark.parametrize('folder', [ROOT, *PACKAGES], ids=lambda p: p.name)
def test_licence_files_are_the_declared_apache_2(folder: pathlib.Path) -> None:
    text = (folder / 'LICENSE').read_text()
    assert 'Apache License' in text and 'Version 2.0, January 2004' in text
    assert 'END OF TERMS AND CONDITIONS' in text
    if folder != ROOT:
        assert text == (ROOT / 'LICENSE').read_text()
        assert parse_package(str(folder / 'package.xml')).licenses == ['Apache-2.0']
        if (folder / 'CMakeLists.txt').is_file():              # installed beside package.xml
            assert 'install(FILES LICENSE DESTINATION share/${PROJECT_NAME})' in \
                (folder / 'CMakeLists.txt').read_text()
    assert len(PACKAGES) == 5


def rosdep_tool() -> types.ModuleType:
    """tools/rosdep_keys.py, the key check (a script, not a package)."""
    spec = importlib.util.spec_from_file_location('rosdep_keys', ROOT / 'tools' / 'rosdep_keys.py')
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)       # its dataclass looks its module up
    spec.loader.exec_module(sys.modules[spec.name])
    return sys.modules[spec.name]


def test_every_dependency_is_a_rosdep_key_that_exists_for_jazzy() -> None:
    """
    Every build, exec and test dependency of every package resolves for Jazzy.

    Offline, against tools/rosdep-keys-jazzy.tsv: the keys as looked up in rosdistro (its
    commit in the file) by `python tools/rosdep_keys.py --rosdistro DIR --write`. The record
    lists exactly the keys in use, so a new dependency fails here until it is looked up.
    """
    tool = rosdep_tool()
    record = tool.read_record()
    assert tool.offline_problems(tool.package_files(), record) == []
    assert re.fullmatch(r'[0-9a-f]{40} \d{4}-\d{2}-\d{2}', tool.record_commit())
    for key, (where, detail) in record.items():
        assert where in (*tool.ROSDEP_FILES, tool.DISTRIBUTION_FILE), key
        assert detail.startswith('repository ') if where == tool.DISTRIBUTION_FILE else \
            re.fullmatch(r'ubuntu noble: (apt|pip|source)', detail), (key, detail)
    assert {key for key, (_, detail) in record.items() if detail.endswith(': pip')} == PIP_ONLY


def test_the_key_check_flags_what_it_should(tmp_path: pathlib.Path) -> None:
    """An unknown or unused key offline; a key without a Noble rule against rosdistro."""
    tool = rosdep_tool()
    package = tmp_path / 'src' / 'demo_pkg' / 'package.xml'
    package.parent.mkdir(parents=True)
    package.write_text(
        '<?xml version="1.0"?>\n<package format="3">\n  <name>demo_pkg</name>\n'
        '  <version>0.1.0</version>\n  <description>d</description>\n'
        '  <maintainer email="m@example.com">m</maintainer>\n  <license>Apache-2.0</license>\n'
        '  <depend>rclpy</depend>\n  <test_depend>no_such_key</test_depend>\n'
        '  <exec_depend condition="$ROS_VERSION == 1">rospy</exec_depend>\n</package>\n')
    record = {'rclpy': ('jazzy/distribution.yaml', 'repository rclpy'),
              'python3-gone': ('rosdep/python.yaml', 'ubuntu noble: apt')}
    problems = tool.offline_problems([package], record)
    assert len(problems) == 2, problems
    assert problems[0].startswith('no_such_key: not in') and 'demo_pkg test_depend' in problems[0]
    assert problems[1].startswith('python3-gone: in')
    (tmp_path / 'rosdep').mkdir()
    (tmp_path / 'jazzy').mkdir()
    (tmp_path / 'jazzy' / 'distribution.yaml').write_text(
        'repositories:\n  rclpy:\n    release:\n      version: 7.1.6-1\n'
        '  common_interfaces:\n    release:\n      packages: [std_msgs]\n      version: 5.3.6-1\n'
        '  unreleased:\n    source:\n      version: jazzy\n')
    (tmp_path / 'rosdep' / 'base.yaml').write_text(
        'cppcheck:\n  debian: [cppcheck]\n  ubuntu: [cppcheck]\n'
        'old-only:\n  ubuntu:\n    focal: [old]\n    noble: null\n')
    (tmp_path / 'rosdep' / 'python.yaml').write_text(
        'python3-x-pip:\n  ubuntu:\n    pip:\n      packages: [x]\n'
        'python3-debian-only:\n  debian: [python3-y]\n')
    found = tool.lookup(tmp_path, {'rclpy', 'std_msgs', 'unreleased', 'cppcheck', 'old-only',
                                   'python3-x-pip', 'python3-debian-only', 'common_interfaces'})
    assert found == {
        'rclpy': ('jazzy/distribution.yaml', 'repository rclpy'),
        'std_msgs': ('jazzy/distribution.yaml', 'repository common_interfaces'),
        'common_interfaces': None, 'unreleased': None, 'old-only': None,
        'python3-debian-only': None,
        'cppcheck': ('rosdep/base.yaml', 'ubuntu noble: apt'),
        'python3-x-pip': ('rosdep/python.yaml', 'ubuntu noble: pip'),
    }


def test_the_core_declares_pybind11_and_the_python_headers_and_finds_pybind11_config_first() \
        -> None:
    package = parse_package(str(CORE / 'package.xml'))
    assert {'pybind11_vendor', 'python3-dev'} <= {d.name for d in package.build_depends}
    cmake = (CORE / 'CMakeLists.txt').read_text()
    config = cmake.index('find_package(pybind11 CONFIG QUIET)')
    assert cmake.index('find_package(pybind11_vendor QUIET)') < config
    fallback = cmake.index('COMMAND "${Python3_EXECUTABLE}" -m pybind11 --cmakedir')
    assert config < cmake.index('if(NOT pybind11_FOUND)') < fallback


def test_colcon_runs_this_suite_with_the_same_options() -> None:
    """
    Check that colcon's pytest step, run in the package folder, runs this suite.

    Its pytest.ini must point at this suite with the options of the top-level pytest.ini, and
    pytest must be a test dependency.
    """
    top, package = ini_options(ROOT / 'pytest.ini'), ini_options(PKG / 'pytest.ini')
    assert (PKG / package.pop('testpaths')).resolve() == ROOT / top.pop('testpaths')
    assert package == top
    setup = (PKG / 'setup.py').read_text().replace('"', "'")          # any quote style
    assert "tests_require=['pytest']" in setup.replace('"', "'")
    assert 'python3-pytest' in {d.name for d in parse_package(str(PKG / 'package.xml'))
                                .test_depends}


def console_scripts() -> dict[str, str]:
    """Return setup.py's console_scripts, name -> module:function (read from its AST)."""
    tree = ast.parse((PKG / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    out = {}
                    for item in value.elts:                  # f'NAME = {PACKAGE}.module:f'
                        text = ast.unparse(item).lstrip('f').strip('\'"')
                        name, target = (s.strip() for s in text.split('='))
                        out[name] = target.replace('{PACKAGE}', 'pr_singularity_monitor')
                    return out
    raise AssertionError('no console_scripts in setup.py')


def test_executables_are_snake_case_nodes_and_one_tools_entry() -> None:
    scripts = console_scripts()
    assert set(scripts) == {'monitor', 'replay', 'dashboard', 'incident_recorder', 'governor',
                            'singularity_tools'}
    for name, target in scripts.items():
        assert re.fullmatch(r'[a-z][a-z0-9_]*', name), name
        module, _, function = target.partition(':')
        assert module.startswith('pr_singularity_monitor.') and function, target


def launch_calls(name: str) -> list[ast.Call]:
    tree = ast.parse(LAUNCH.read_text())
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == name]


def keywords(call: ast.Call) -> dict[str, ast.expr]:
    return {k.arg: k.value for k in call.keywords}


def documented_launch_arguments() -> dict[str, str]:
    """`name` -> default from the launch section of docs/nodes.md ('- `name` (default X): ...')."""
    text = (ROOT / 'docs' / 'nodes.md').read_text()
    section = text.split('## Launch file', 1)[1].split('\n## ', 1)[0]
    return dict(re.findall(r'^- `(\w+)` \(default ([^)]*)\)', section, re.MULTILINE))


def test_launch_file_names_existing_packages_executables_and_files() -> None:
    scripts = console_scripts()
    nodes = launch_calls('Node')
    assert len(nodes) == 4
    started = set()
    for call in nodes:
        kw = keywords(call)
        assert ast.unparse(kw['package']) == 'PACKAGE'
        executable = kw['executable'].value
        assert executable in scripts
        module = __import__(scripts[executable].split(':')[0], fromlist=['NODE_NAME'])
        assert kw['name'].value == module.NODE_NAME          # the params files' and docs' name
        assert ast.unparse(kw['namespace']) == 'namespace'
        started.add(executable)
    assert started == {'monitor', 'dashboard', 'incident_recorder', 'governor'}
    assert re.search(r"^PACKAGE = 'pr_singularity_monitor'$", LAUNCH.read_text(), re.MULTILINE)
    shipped = [c.args[0].value for c in launch_calls('shipped')]
    assert shipped == ['monitor.yaml', 'dashboard.yaml', 'incident_recorder.yaml',
                       'governor.yaml']
    setup = (PKG / 'setup.py').read_text().replace('"', "'")          # any quote style
    for file in shipped:
        assert (PKG / 'config' / file).is_file()
    assert "glob('config/*.yaml')" in setup
    assert "glob('launch/*.launch.py')" in setup
    from ament_index_python.packages import get_package_share_directory

    share = pathlib.Path(get_package_share_directory('pr_singularity_monitor'))
    assert (share / 'launch' / LAUNCH.name).is_file()             # what FindPackageShare finds
    for file in shipped:
        assert (share / 'config' / file).is_file()
    assert (share / 'LICENSE').is_file()


def test_launch_arguments_are_the_documented_ones() -> None:
    declared = {}
    for call in launch_calls('DeclareLaunchArgument'):
        default = keywords(call)['default_value']
        declared[call.args[0].value] = (
            repr(default.value) if isinstance(default, ast.Constant)
            else f'shipped {default.args[0].value}')
    documented = documented_launch_arguments()
    assert set(declared) == set(documented)
    for name, default in declared.items():
        assert documented[name].strip('`') == default.strip("'") or \
            documented[name].strip('`') == default, name
    text = LAUNCH.read_text()
    assert 'if DISCOVERY_RANGE not in os.environ:' in text
    assert launch_calls('SetEnvironmentVariable')[0].args[1].value == 'LOCALHOST'
