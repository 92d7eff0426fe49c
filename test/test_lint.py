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
Run the ROS linters as ament packages run them, in-process.

ament_flake8 with ament's own configuration (max line 99, single quotes, import order,
docstrings), ament_pep257 with the 'ament' convention, and the licence header that
ament_copyright accepts for Apache-2.0 in every Python, C++ and CMake file (its
`apache2_header.txt` template after a 'Copyright YEAR HOLDER' line). ament_copyright itself has
no wheel on PyPI for Jazzy: docs/setup.md says how to run it from the ament_lint sources; it
runs here too whenever it is importable.
"""

from __future__ import annotations

import collections
import contextlib
import io
import os
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = ROOT / 'src' / 'pr_singularity_monitor'
LINTED = [PKG / 'pr_singularity_monitor', PKG / 'launch', PKG / 'setup.py', ROOT / 'test']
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
    findings = flake8_findings([str(p) for p in LINTED])
    assert findings == collections.Counter(), f'{sum(findings.values())} findings: {findings}'


def test_ament_pep257_reports_nothing() -> None:
    findings = pep257_findings([str(p) for p in LINTED])
    assert findings == collections.Counter(), f'{sum(findings.values())} findings: {findings}'


def test_every_source_file_carries_the_apache_header() -> None:
    files = headed_files()
    assert len(files) > 100, len(files)
    missing = licence_findings(files)
    assert missing == [], f'{len(missing)} files without the licence header: {missing[:10]}'


def test_ament_copyright_reports_nothing_where_it_is_installed() -> None:
    """The real ament_copyright, when importable (installed from the ament_lint sources)."""
    try:
        from ament_copyright.main import main as ament_copyright
    except ImportError:
        return                      # not on PyPI for Jazzy: the header test above stands in
    with contextlib.redirect_stdout(io.StringIO()) as out:
        rc = ament_copyright([str(p) for p in headed_files() if p.suffix != '.txt'])
    assert rc == 0, out.getvalue()[-2000:]
