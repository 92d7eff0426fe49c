# Copyright 2026 pr-singularity-monitor maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Run the ROS linters as ament packages run them, in-process.

ament_flake8 with ament's own configuration (max line 99, single quotes, import order,
docstrings), ament_pep257 with the 'ament' convention, and an SPDX licence line in every
Python file.

ament_copyright has no wheel on PyPI for Jazzy, so the copyright check is the SPDX form: a
'# Copyright YEAR HOLDER' line and '# SPDX-License-Identifier: Apache-2.0' (the licence that
package.xml declares) in the first lines of each file.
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
HEADER_LINES = 5
COPYRIGHT = re.compile(r'^# Copyright \d{4}(-\d{4})? \S.*$', re.MULTILINE)
SPDX = '# SPDX-License-Identifier: Apache-2.0'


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


def licence_findings(files: list[pathlib.Path]) -> list[str]:
    """Files without a copyright line and the SPDX line in their first lines."""
    missing = []
    for path in files:
        head = '\n'.join(path.read_text().splitlines()[:HEADER_LINES])
        if not COPYRIGHT.search(head) or SPDX not in head.splitlines():
            missing.append(str(path.relative_to(ROOT)) if path.is_relative_to(ROOT)
                           else str(path))
    return missing


def test_the_linters_see_what_they_should(tmp_path: pathlib.Path) -> None:
    """The three checks are live: each flags a file written to break it, and passes a clean one."""
    bad = tmp_path / 'bad.py'
    bad.write_text('def f():\n    """no period"""\n    return "x"\n')
    good = tmp_path / 'good.py'
    good.write_text(f'# Copyright 2026 pr-singularity-monitor maintainers\n{SPDX}\n'
                    '"""A module."""\n\n\ndef f():\n    """Return x."""\n    return \'x\'\n')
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


def test_every_python_file_carries_copyright_and_spdx_lines() -> None:
    missing = licence_findings(python_files())
    assert missing == [], f'{len(missing)} files without the licence lines: {missing[:10]}'


def test_every_cpp_and_cmake_file_carries_copyright_and_spdx_lines() -> None:
    """Check the C++ sources and CMake files of every package for the same two lines."""
    files = [p for p in sorted((ROOT / 'src').rglob('*'))
             if p.suffix in ('.hpp', '.cpp') or p.name == 'CMakeLists.txt']
    assert files, 'no C++ or CMake files found'
    missing = []
    for path in files:
        head = '\n'.join(path.read_text().splitlines()[:HEADER_LINES])
        if not re.search(r'^(//|#) Copyright \d{4}', head, re.MULTILINE) or \
                'SPDX-License-Identifier: Apache-2.0' not in head:
            missing.append(str(path.relative_to(ROOT)))
    assert missing == [], f'{len(missing)} files without the licence lines: {missing}'
