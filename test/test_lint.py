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
Run Jazzy's linters (the set ament_lint_common runs) on the repository, as ament runs them.

In-process: ament_flake8 with ament's own configuration (max line 99, single quotes, import
order, docstrings) on the Python package, the suite and tools/*.py; ament_pep257 with the
'ament' convention; the licence header that ament_copyright accepts for Apache-2.0 in every
Python, C++ and CMake file (its `apache2_header.txt` template after a 'Copyright YEAR HOLDER'
line), and ament_copyright itself wherever it is importable (it has no wheel on PyPI).

As programs (`python -m <linter>.main`, the pinned wheels): ament_cpplint, ament_uncrustify
(uncrustify 0.78.1 of the uncrustify_vendor wheel, with ament's 0.78 configuration) and
ament_cppcheck (Debian's cppcheck) on the two C++ packages, ament_lint_cmake on the CMake files
of the four CMake packages, ament_xmllint (Debian's xmllint) on every package.xml. Each is shown
to be live first: it flags a file written to break it. docs/setup.md, "Linters", says how to
run each by hand and what they reported.
"""

from __future__ import annotations

import collections
import contextlib
import io
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = ROOT / 'src' / 'pr_singularity_monitor'
LINTED = [PKG / 'pr_singularity_monitor', PKG / 'launch', PKG / 'setup.py', ROOT / 'test']
FLAKE8_LINTED = LINTED + sorted((ROOT / 'tools').glob('*.py'))
"""ament_flake8 also reads tools/*.py (ament_pep257 not: their module docstrings keep the
summary on the first line, D213 under the ament convention)."""
CPP_PACKAGES = [ROOT / 'src' / 'pr_singularity_core', ROOT / 'src' / 'pr_singularity_core_example']
CPP_INCLUDE_DIRS = {CPP_PACKAGES[0]: [CPP_PACKAGES[0] / 'include']}
"""The include directories ament_cmake_cppcheck passes: the package's own targets' ones."""
CMAKE_PACKAGES = [ROOT / 'src' / name for name in
                  ('pr_msgs', 'pr_singularity_monitor_msgs', 'pr_singularity_core',
                   'pr_singularity_core_example')]
PACKAGE_XMLS = sorted((ROOT / 'src').glob('*/package.xml'))
CPPLINT = 'ament_cpplint'
UNCRUSTIFY = 'ament_uncrustify'
CPPCHECK = 'ament_cppcheck'
LINT_CMAKE = 'ament_lint_cmake'
XMLLINT = 'ament_xmllint'
SUMMARY = {
    CPPLINT: r'Total errors found: (\d+)',
    UNCRUSTIFY: r'(\d+) files with code style divergence',
    CPPCHECK: r'(\d+) errors',
    LINT_CMAKE: r'(\d+) errors',
    XMLLINT: r'(\d+) files are invalid',
}
"""Each linter's summary line when it found something ('No problems found' otherwise)."""
UNCRUSTIFY_VERSION = '0.78.1'
"""Jazzy's uncrustify (uncrustify_vendor 3.0.1); ament_uncrustify picks its 0.78 configuration
for exactly this version and the 0.72 one for any other."""
SCHEMA_URL = 'http://download.ros.org/schema/'
SCHEMA_DIR = 'ROS_PACKAGE_SCHEMA_DIR'
"""A folder holding package_format3.xsd and package_common.xsd (REP 149's schema), for
ament_xmllint's schema check without network: the package.xml files name the schema by its
download.ros.org address, which xmllint fetches."""
HEADER_LINES = 16
COPYRIGHT = re.compile(r'^(#|//) Copyright \d{4}(-\d{4})? \S.*$', re.MULTILINE)
APACHE_HEADER = """Licensed under the Apache License, Version 2.0 (the "License");
you may not use this file except in compliance with the License.
You may obtain a copy of the License at

    http://www.apache.org/licenses/LICENSE-2.0

Unless required by applicable law or agreed to in writing, software
distributed under the License is distributed on an "AS IS" BASIS,
WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
See the License for the specific language governing permissions and
limitations under the License."""
"""ament_copyright's apache2 header (ament_lint 0.17, jazzy) without its copyright line."""
HEADED = [ROOT / 'src', ROOT / 'test', ROOT / 'tools']
"""Where every Python, C++ and CMake file carries the header (ament_copyright's extensions)."""


def python_files() -> list[pathlib.Path]:
    files = []
    for path in LINTED:
        files += [path] if path.is_file() else sorted(path.rglob('*.py'))
    return [f for f in files if '__pycache__' not in f.parts]


def flake8_findings(paths: list[str]) -> collections.Counter[str]:
    """ament_flake8's findings by code, with the configuration ament_flake8 ships."""
    import ament_flake8
    from ament_flake8.main import generate_flake8_report

    config = os.path.join(os.path.dirname(ament_flake8.__file__), 'configuration',
                          'ament_flake8.ini')
    sink = io.TextIOWrapper(io.BytesIO())           # flake8 writes to sys.stdout.buffer
    with contextlib.redirect_stdout(sink):
        report = generate_flake8_report(config, paths, [])
    return collections.Counter(error.code for error in report.errors)


def pep257_findings(paths: list[str]) -> collections.Counter[str]:
    """ament_pep257's findings by code, with its default 'ament' convention."""
    from ament_pep257.main import _ament_ignore, generate_pep257_report

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        report = generate_pep257_report(paths, [], ','.join(_ament_ignore), '', 'ament', '', '')
    return collections.Counter(e['category'] for _, errors in report for e in errors)


def _words(text: str) -> str:
    return ' '.join(text.split())


def licence_findings(files: list[pathlib.Path]) -> list[str]:
    """Files whose first comment block lacks the copyright line or the Apache-2.0 header."""
    missing = []
    for path in files:
        lines = path.read_text(errors='replace').splitlines()
        if lines and lines[0].startswith('#!'):
            lines = lines[1:]
        block = []
        for line in lines[:HEADER_LINES]:
            if not line.startswith(('#', '//')):
                break
            block.append(line)
        head = '\n'.join(block)
        text = '\n'.join(re.sub(r'^(#|//) ?', '', line) for line in block)
        if not COPYRIGHT.search(head) or _words(APACHE_HEADER) not in _words(text):
            missing.append(str(path.relative_to(ROOT)) if path.is_relative_to(ROOT)
                           else str(path))
    return missing


def headed_files() -> list[pathlib.Path]:
    """Every Python, C++ and CMake file of the packages, the suite and the tools."""
    files = []
    for folder in HEADED:
        for path in sorted(folder.rglob('*')):
            if '__pycache__' in path.parts or not path.is_file():
                continue
            if path.suffix in ('.py', '.cpp', '.hpp', '.h', '.cmake') or \
                    path.name == 'CMakeLists.txt':
                files.append(path)
    return files


def test_the_linters_see_what_they_should(tmp_path: pathlib.Path) -> None:
    """The three checks are live: each flags a file written to break it, and passes a clean one."""
    bad = tmp_path / 'bad.py'
    bad.write_text('def f():\n    """no period"""\n    return "x"\n')
    good = tmp_path / 'good.py'
    header = ''.join(f'# {line}'.rstrip() + '\n' for line in
                     ['Copyright 2026 pr-singularity-monitor maintainers', '',
                      *APACHE_HEADER.splitlines()])
    good.write_text(f'{header}\n"""A module."""\n\n\ndef f():\n    """Return x."""\n'
                    "    return 'x'\n")
    assert flake8_findings([str(bad)])['Q000'] == 1
    assert flake8_findings([str(good)]) == collections.Counter()
    assert pep257_findings([str(bad)])['D400'] == 1
    assert pep257_findings([str(good)]) == collections.Counter()
    assert licence_findings([bad, good]) == [str(bad)]


def test_ament_flake8_reports_nothing() -> None:
    findings = flake8_findings([str(p) for p in FLAKE8_LINTED])
    assert findings == collections.Counter(), f'{sum(findings.values())} findings: {findings}'


def test_ament_pep257_reports_nothing() -> None:
    findings = pep257_findings([str(p) for p in LINTED])
    assert findings == collections.Counter(), f'{sum(findings.values())} findings: {findings}'


def test_every_source_file_carries_the_apache_header() -> None:
    files = headed_files()
    assert len(files) > 100, len(files)
    missing = licence_findings(files)
    assert missing == [], f'{len(missing)} files without the licence header: {missing[:10]}'


def test_ament_copyright_reports_nothing_where_it_is_installed(tmp_path: pathlib.Path) -> None:
    """The real ament_copyright, when importable (installed from the ament_lint sources)."""
    try:
        from ament_copyright.main import main as ament_copyright
    except ImportError:
        pytest.skip('ament_copyright is not installed (no wheel on PyPI): '
                    'test_every_source_file_carries_the_apache_header stands in')
    bad = tmp_path / 'bad.py'
    bad.write_text('"""No notice."""\n')
    with contextlib.redirect_stdout(io.StringIO()) as out, \
            contextlib.redirect_stderr(io.StringIO()):
        assert ament_copyright([str(bad)]) == 1, out.getvalue()
    with contextlib.redirect_stdout(io.StringIO()) as out, \
            contextlib.redirect_stderr(io.StringIO()) as err:
        rc = ament_copyright([str(ROOT / d) for d in ('src', 'test', 'tools')])
    assert rc == 0, (out.getvalue() + err.getvalue())[-2000:]
    assert re.search(r'No problems found, checked \d{3,} files', out.getvalue()), out.getvalue()


def uncrustify_bin_dir() -> pathlib.Path:
    """Return where the uncrustify_vendor wheel puts uncrustify (opt/uncrustify_vendor/bin)."""
    from ament_index_python.packages import get_package_prefix, PackageNotFoundError

    try:
        prefix = pathlib.Path(get_package_prefix('uncrustify_vendor'))
    except PackageNotFoundError:
        prefix = pathlib.Path(sys.prefix)
    return prefix / 'opt' / 'uncrustify_vendor' / 'bin'


def linter_env(catalog: pathlib.Path | None = None) -> dict[str, str]:
    """
    Return the environment the linters run in.

    uncrustify 0.78.1 first on PATH; cppcheck run whatever its version (Jazzy's ament_cppcheck
    skips every cppcheck 2.x unless AMENT_CPPCHECK_ALLOW_SLOW_VERSIONS is set); an XML catalog
    for xmllint when one is given.
    """
    env = dict(os.environ)
    env['PATH'] = f'{uncrustify_bin_dir()}{os.pathsep}{env.get("PATH", os.defpath)}'
    env['AMENT_CPPCHECK_ALLOW_SLOW_VERSIONS'] = '1'
    if catalog is not None:
        env['XML_CATALOG_FILES'] = str(catalog)
    return env


def run_linter(linter: str, args: list[str], catalog: pathlib.Path | None = None,
               cwd: pathlib.Path = ROOT) -> tuple[int, int, str]:
    """(exit code, findings, output) of `python -m <linter>.main ARGS`."""
    proc = subprocess.run([sys.executable, '-m', f'{linter}.main', *args], cwd=cwd,
                          env=linter_env(catalog), capture_output=True, text=True,
                          timeout=300)              # cppcheck on both packages takes ~5 s
    out = proc.stdout + proc.stderr
    match = re.search(SUMMARY[linter], out)
    if match:
        return proc.returncode, int(match.group(1)), out
    assert 'No problems found' in out, f'{linter}: no summary (exit {proc.returncode}):\n{out}'
    return proc.returncode, 0, out


def assert_clean(linter: str, args: list[str], catalog: pathlib.Path | None = None) -> str:
    rc, findings, out = run_linter(linter, args, catalog)
    assert (rc, findings) == (0, 0), f'{linter}: {findings} findings (exit {rc}):\n{out[-4000:]}'
    return out


def cppcheck_args(package: pathlib.Path) -> list[str]:
    includes = [str(d) for d in CPP_INCLUDE_DIRS.get(package, [])]
    return [str(package)] + (['--include_dirs', *includes] if includes else [])


def cmake_files(packages: list[pathlib.Path]) -> list[pathlib.Path]:
    return [f for p in packages for f in sorted(p.rglob('*'))
            if f.name == 'CMakeLists.txt' or f.suffix == '.cmake']


def schema_catalog(tmp_path: pathlib.Path) -> pathlib.Path | None:
    """Write an XML catalog: the schema's address -> $ROS_PACKAGE_SCHEMA_DIR, when it is set."""
    folder = os.environ.get(SCHEMA_DIR)
    if not folder:
        return None
    assert (pathlib.Path(folder) / 'package_format3.xsd').is_file(), folder
    catalog = tmp_path / 'catalog.xml'
    catalog.write_text(
        '<?xml version="1.0"?>\n'
        '<catalog xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">\n'
        f'  <rewriteURI uriStartString="{SCHEMA_URL}" '
        f'rewritePrefix="{pathlib.Path(folder).resolve().as_uri()}/"/>\n'
        '</catalog>\n')
    return catalog


def schema_unreachable(out: str) -> bool:
    """Tell whether xmllint only could not load the schema (no network, no catalog)."""
    return (f"Failed to locate the main schema resource at '{SCHEMA_URL}" in out
            and 'parser error : Opening and ending tag mismatch' not in out
            and 'fails to validate' not in out)


def without_schema(files: list[pathlib.Path], folder: pathlib.Path) -> list[pathlib.Path]:
    """Copy the files without their xml-model line (xmllint then checks the XML only)."""
    copies = []
    for path in files:
        copy = folder / path.parent.name / path.name
        copy.parent.mkdir(parents=True)
        copy.write_text(re.sub(r'<\?xml-model [^>]*\?>\n?', '', path.read_text()))
        copies.append(copy)
    return copies


BAD_CPP = 'int f(double x)\n{\n    return (int)x;\n}\n'
"""A C-style cast (cpplint: readability/casting), indented by 4 (uncrustify: ament's is 2)."""
BAD_CPPCHECK = 'int f()\n{\n  int a[2] = {0, 0};\n  return a[2];\n}\n'
"""An out-of-bounds read (cppcheck: arrayIndexOutOfBounds)."""
BAD_CMAKE = 'cmake_minimum_required(VERSION 3.8)\nPROJECT(bad) \n'
"""Mixed-case commands, a trailing blank (lint_cmake: readability/mixedcase, whitespace/eol)."""
BAD_XML = '<?xml version="1.0"?>\n<package format="3">\n  <name>bad</nam>\n</package>\n'
"""A mismatched tag."""
MISORDERED_XML = """<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" \
schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>misordered</name>
  <version>0.1.0</version>
  <description>License before maintainer: well-formed, against the schema.</description>
  <license>Apache-2.0</license>
  <maintainer email="someone@example.com">someone</maintainer>
</package>
"""


def test_the_cpp_cmake_and_xml_linters_see_what_they_should(tmp_path: pathlib.Path) -> None:
    """Each linter run as a program flags a file written to break it."""
    (tmp_path / 'bad.cpp').write_text(BAD_CPP)
    (tmp_path / 'oob.cpp').write_text(BAD_CPPCHECK)
    (tmp_path / 'CMakeLists.txt').write_text(BAD_CMAKE)
    (tmp_path / 'package.xml').write_text(BAD_XML)
    rc, findings, out = run_linter(CPPLINT, [str(tmp_path / 'bad.cpp')])
    assert rc == 1 and findings >= 1 and 'readability/casting' in out, out
    rc, findings, out = run_linter(UNCRUSTIFY, [str(tmp_path / 'bad.cpp')])
    assert rc == 1 and findings == 1, out
    rc, findings, out = run_linter(CPPCHECK, [str(tmp_path / 'oob.cpp')])
    assert rc == 1 and findings >= 1 and 'arrayIndexOutOfBounds' in out, out
    rc, findings, out = run_linter(LINT_CMAKE, [str(tmp_path / 'CMakeLists.txt')])
    assert rc == 1 and findings >= 2 and 'readability/mixedcase' in out, out
    rc, findings, out = run_linter(XMLLINT, [str(tmp_path / 'package.xml')])
    assert rc == 1 and findings == 1 and 'mismatch' in out, out


def test_uncrustify_is_jazzys_and_gets_ament_s_0_78_configuration() -> None:
    binary = shutil.which('uncrustify', path=linter_env()['PATH'])
    assert binary and pathlib.Path(binary).parent == uncrustify_bin_dir(), binary
    version = subprocess.run([binary, '--version'], capture_output=True, text=True, check=True)
    found = re.match(r'^Uncrustify[^0-9]*([0-9]*\.[0-9]*\.[0-9]*)', version.stdout)  # as ament's
    assert found and found.group(1) == UNCRUSTIFY_VERSION, version.stdout
    import ament_uncrustify

    config = pathlib.Path(ament_uncrustify.__file__).parent / 'configuration'
    assert (config / 'ament_code_style_0_78.cfg').is_file()


@pytest.mark.parametrize('package', CPP_PACKAGES, ids=lambda p: p.name)
def test_ament_cpplint_reports_nothing(package: pathlib.Path) -> None:
    assert 'Done processing' in assert_clean(CPPLINT, [str(package)])


@pytest.mark.parametrize('package', CPP_PACKAGES, ids=lambda p: p.name)
def test_ament_uncrustify_reports_nothing(package: pathlib.Path) -> None:
    assert 'No code style divergence' in assert_clean(UNCRUSTIFY, [str(package)])


@pytest.mark.parametrize('package', CPP_PACKAGES, ids=lambda p: p.name)
def test_ament_cppcheck_reports_nothing(package: pathlib.Path) -> None:
    assert_clean(CPPCHECK, cppcheck_args(package))


def test_ament_lint_cmake_reports_nothing() -> None:
    files = cmake_files(CMAKE_PACKAGES)
    assert len(files) >= 4, files
    assert_clean(LINT_CMAKE, [str(f) for f in files])


def test_every_cmake_package_runs_ament_lint_auto_when_there_is_one() -> None:
    """ament_lint_auto under BUILD_TESTING, found QUIET (the PyPI wheels have none)."""
    from catkin_pkg.package import parse_package

    for package in CMAKE_PACKAGES:
        cmake = (package / 'CMakeLists.txt').read_text()
        block = cmake[cmake.index('if(BUILD_TESTING)\n  find_package(ament_lint_auto QUIET)'):]
        assert 'ament_lint_auto_find_test_dependencies()' in block.split('endif()')[0], package
        assert cmake.index('ament_lint_auto_find_test_dependencies()') < \
            cmake.rindex('ament_package()')
        tests = {d.name for d in parse_package(str(package / 'package.xml')).test_depends}
        assert {'ament_lint_auto', 'ament_lint_common'} <= tests, package


def test_ament_xmllint_reports_nothing(tmp_path: pathlib.Path) -> None:
    """
    Every package.xml is well-formed and, where the schema can be had, valid against it.

    xmllint fetches the schema from its address in the file; with no network (CI) and no
    $ROS_PACKAGE_SCHEMA_DIR the schema check cannot run, and ament_xmllint checks the XML of
    copies without the schema line (test_packaging.py validates them with catkin_pkg).
    """
    assert len(PACKAGE_XMLS) == 5
    catalog = schema_catalog(tmp_path)
    rc, findings, out = run_linter(XMLLINT, [str(p) for p in PACKAGE_XMLS], catalog)
    if catalog is None and findings and schema_unreachable(out):
        print(f'ament_xmllint: the schema at {SCHEMA_URL} cannot be loaded; the XML only')
        copies = without_schema(PACKAGE_XMLS, tmp_path / 'copies')
        assert_clean(XMLLINT, [str(p) for p in copies])
        return
    assert (rc, findings) == (0, 0), out


def test_ament_xmllint_checks_the_schema_where_it_can(tmp_path: pathlib.Path) -> None:
    """A well-formed package.xml against the schema's element order: flagged, or unreachable."""
    bad = tmp_path / 'package.xml'
    bad.write_text(MISORDERED_XML)
    catalog = schema_catalog(tmp_path)
    rc, findings, out = run_linter(XMLLINT, [str(bad)], catalog)
    assert rc == 1 and findings == 1, out
    if catalog is not None:
        assert 'fails to validate' in out, out
    else:
        assert 'fails to validate' in out or schema_unreachable(out), out
