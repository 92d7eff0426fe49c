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
Check that every dependency of every package.xml under src/ is a rosdep key that exists.

A key exists for ROS 2 Jazzy when rosdep resolves it: a package of this workspace (rosdep
install --ignore-src), a package released into Jazzy (rosdistro's jazzy/distribution.yaml), or
a system key with a rule for Ubuntu Noble, Jazzy's platform (rosdistro's rosdep/base.yaml and
rosdep/python.yaml).

Two modes:

  python tools/rosdep_keys.py --rosdistro DIR [--write]
      DIR holds rosdistro's rosdep/base.yaml, rosdep/python.yaml and jazzy/distribution.yaml
      (a checkout of the rosdistro repository). Every key is looked up there; --write then
      rewrites tools/rosdep-keys-jazzy.tsv, the pinned record of the keys this repository uses,
      where each was found and the rosdistro commit.
  python tools/rosdep_keys.py
      Offline (CI has no network): every key against tools/rosdep-keys-jazzy.tsv, which must
      list exactly the keys in use. test/test_packaging.py runs this check.

Exit code 0 when every key resolves, 1 otherwise (the keys are printed).
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import subprocess
import sys
import warnings

ROOT = pathlib.Path(__file__).resolve().parent.parent
RECORD = ROOT / 'tools' / 'rosdep-keys-jazzy.tsv'
DISTRO = 'jazzy'
PLATFORM = ('ubuntu', 'noble')
CONDITIONS = {'ROS_VERSION': '2', 'ROS_DISTRO': DISTRO, 'ROS_PYTHON_VERSION': '3'}
DEPENDS = ('build_depends', 'buildtool_depends', 'build_export_depends',
           'buildtool_export_depends', 'exec_depends', 'test_depends', 'doc_depends')
ROSDEP_FILES = ('rosdep/base.yaml', 'rosdep/python.yaml')
DISTRIBUTION_FILE = f'{DISTRO}/distribution.yaml'


@dataclasses.dataclass(frozen=True)
class Use:
    """One dependency line: the key, the package that declares it, the kind of dependency."""

    key: str
    package: str
    kind: str


def package_files(root: pathlib.Path = ROOT) -> list[pathlib.Path]:
    return sorted((root / 'src').glob('*/package.xml'))


def uses(files: list[pathlib.Path]) -> tuple[set[str], list[Use]]:
    """Return the workspace's package names and every dependency of those packages."""
    from catkin_pkg.package import parse_package

    names, found = set(), []
    for path in files:
        package = parse_package(str(path))
        with warnings.catch_warnings():         # catkin_pkg's conditions use pyparsing's old names
            warnings.simplefilter('ignore', DeprecationWarning)
            package.evaluate_conditions(CONDITIONS)
        names.add(package.name)
        for kind in DEPENDS:
            for dep in getattr(package, kind):
                if dep.evaluated_condition is not False:
                    found.append(Use(dep.name, package.name, kind.replace('depends', 'depend')))
    return names, found


def external_keys(files: list[pathlib.Path]) -> dict[str, list[Use]]:
    """Return every key that rosdep resolves outside the workspace, with where it is declared."""
    names, found = uses(files)
    keys: dict[str, list[Use]] = {}
    for use in found:
        if use.key not in names:
            keys.setdefault(use.key, []).append(use)
    return keys


def installer(rule: object, platform: tuple[str, str] = PLATFORM) -> str | None:
    """Return the installer of a rosdep rule on the platform ('apt', 'pip', ...), or None."""
    os_name, release = platform
    if not isinstance(rule, dict) or os_name not in rule:
        return None
    rule = rule[os_name]
    if isinstance(rule, dict) and (release in rule or '*' in rule):
        rule = rule.get(release, rule.get('*'))
    if rule is None:
        return None
    if isinstance(rule, (list, str)):
        return 'apt'                       # the default installer of Debian and Ubuntu
    if isinstance(rule, dict):
        for name in ('apt', 'pip', 'source'):
            if name in rule:
                return name
    return None


def lookup(rosdistro: pathlib.Path, keys: set[str]) -> dict[str, tuple[str, str] | None]:
    """Look the keys up: key -> (file, detail) where rosdistro defines it for Jazzy, or None."""
    import yaml

    released = {}
    distribution = yaml.safe_load((rosdistro / DISTRIBUTION_FILE).read_text())
    for repo, entry in distribution['repositories'].items():
        release = entry.get('release')
        if release and release.get('version'):
            for package in release.get('packages', [repo]):
                released[package] = repo
    rules = {}
    for name in ROSDEP_FILES:
        for key, rule in yaml.safe_load((rosdistro / name).read_text()).items():
            rules.setdefault(key, (name, rule))
    out: dict[str, tuple[str, str] | None] = {}
    for key in sorted(keys):
        if key in released:
            out[key] = (DISTRIBUTION_FILE, f'repository {released[key]}')
        elif key in rules:
            name, rule = rules[key]
            how = installer(rule)
            out[key] = (name, f'{PLATFORM[0]} {PLATFORM[1]}: {how}') if how else None
        else:
            out[key] = None
    return out


def read_record(path: pathlib.Path = RECORD) -> dict[str, tuple[str, str]]:
    """Read the pinned record: key -> (file, detail)."""
    out = {}
    for line in path.read_text().splitlines():
        if line.strip() and not line.startswith('#'):
            key, where, detail = line.split('\t')
            out[key] = (where, detail)
    return out


def record_commit(path: pathlib.Path = RECORD) -> str:
    """Return the rosdistro commit the record was made from (its '# rosdistro commit' line)."""
    for line in path.read_text().splitlines():
        if line.startswith('# rosdistro commit '):
            return ' '.join(line.split()[3:])
    return ''


def offline_problems(files: list[pathlib.Path], record: dict[str, tuple[str, str]]) -> list[str]:
    """List the keys in use but not in the record, and those in the record no package uses."""
    keys = external_keys(files)
    problems = [f'{key}: not in {RECORD.name} (declared by '
                f"{', '.join(sorted({u.package + ' ' + u.kind for u in found}))}); look it up "
                'with --rosdistro' for key, found in sorted(keys.items()) if key not in record]
    problems += [f'{key}: in {RECORD.name} but no package.xml uses it'
                 for key in sorted(set(record) - set(keys))]
    return problems


def git_commit(folder: pathlib.Path) -> str:
    try:
        return subprocess.run(['git', '-C', str(folder), 'log', '-1', '--format=%H %cs'],
                              check=True, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ''


def write_record(found: dict[str, tuple[str, str]], commit: str,
                 path: pathlib.Path = RECORD) -> None:
    lines = [
        '# The rosdep keys of every package.xml under src/ (workspace packages left out), each',
        f'# looked up in rosdistro for ROS 2 {DISTRO.capitalize()} on {PLATFORM[0]} {PLATFORM[1]}:'
        f' {DISTRIBUTION_FILE} (released',
        '# packages) or rosdep/base.yaml and rosdep/python.yaml (system keys, with the',
        '# installer).',
        '# Written by `python tools/rosdep_keys.py --rosdistro DIR --write`; checked offline by',
        '# test/test_packaging.py (every key in use is listed, nothing else).',
        f'# rosdistro commit {commit}',
        '# key\tfile\tdetail',
    ]
    lines += [f'{key}\t{where}\t{detail}' for key, (where, detail) in sorted(found.items())]
    path.write_text('\n'.join(lines) + '\n')


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--rosdistro', type=pathlib.Path,
                        help="a folder with rosdistro's rosdep/*.yaml and "
                        f'{DISTRIBUTION_FILE}')
    parser.add_argument('--commit', default='',
                        help='the rosdistro commit, when DIR is not a git work tree')
    parser.add_argument('--write', action='store_true', help=f'rewrite tools/{RECORD.name}')
    args = parser.parse_args(argv)
    files = package_files()
    keys = external_keys(files)
    if args.rosdistro is None:
        problems = offline_problems(files, read_record())
        for problem in problems:
            print(problem, file=sys.stderr)
        print(f'{len(keys)} keys of {len(files)} packages against {RECORD.name} '
              f'(rosdistro {record_commit()[:12]}): {len(problems)} problems')
        return 1 if problems else 0
    found = lookup(args.rosdistro, set(keys))
    missing = sorted(key for key, where in found.items() if where is None)
    for key in missing:
        print(f'{key}: no rosdep key for {DISTRO} on {" ".join(PLATFORM)} (declared by '
              f"{', '.join(sorted({u.package for u in keys[key]}))})", file=sys.stderr)
    print(f'{len(keys)} keys of {len(files)} packages: {len(missing)} not found')
    if args.write and not missing:
        commit = args.commit or git_commit(args.rosdistro)
        if not commit:
            parser.error('--write needs the rosdistro commit (--commit)')
        write_record({k: v for k, v in found.items() if v is not None}, commit)
    return 1 if missing else 0


if __name__ == '__main__':
    sys.exit(main())
