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
Where a node's parameter values came from: a params file, the command line, or defaults.

rclpy merges every --params-file and -p of the node's arguments into one set of overrides
and does not say which set a value; this module re-reads the same arguments (the process's
--ros-args, which rcl applies in their order, the last one winning) to name the source. When
the arguments are not known (a node made in-process with a Context of its own), an overridden
value is reported as such, without a guess at its origin.
"""

from __future__ import annotations

import re
import typing

import yaml

DEFAULT = 'default'
OVERRIDE = 'override (params file or -p; source not known to the node)'
COMMAND_LINE = 'command line (-p)'
CONSTRUCTOR = 'override given in-process (parameter_overrides)'


def ros_args_items(argv: typing.Sequence[str]) -> list[tuple[str, str]]:
    """Return the ('file', PATH) and ('param', 'NAME:=VALUE') items of --ros-args."""
    items: list[tuple[str, str]] = []
    in_ros = False
    args = list(argv)
    k = 0
    while k < len(args):
        arg = args[k]
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--' and in_ros:
            in_ros = False
        elif in_ros and arg == '--params-file' and k + 1 < len(args):
            items.append(('file', args[k + 1]))
            k += 1
        elif in_ros and arg in ('-p', '--param') and k + 1 < len(args):
            items.append(('param', args[k + 1]))
            k += 1
        k += 1
    return items


def node_key_matches(key: str, fqn: str) -> bool:
    """Tell whether a params-file node key (rcl rules: '/**', '/**/name', ...) names fqn."""
    key = key if key.startswith('/') else '/' + key
    parts = []
    for token in key.strip('/').split('/'):
        if token == '**':
            parts.append('(?:/[^/]+)*')
        else:
            parts.append('/' + re.escape(token).replace(r'\*', '[^/]+'))
    pattern = ''.join(parts) or '/'
    return re.fullmatch(pattern, fqn) is not None


def file_values(path: str, fqn: str) -> dict[str, typing.Any]:
    """Return the ros__parameters a params file gives the node fqn (later keys win)."""
    try:
        with open(path, encoding='utf-8') as fh:
            data = yaml.safe_load(fh) or {}
    except (OSError, yaml.YAMLError):
        return {}
    out: dict[str, typing.Any] = {}
    if isinstance(data, dict):
        for key, section in data.items():
            if (isinstance(section, dict) and node_key_matches(str(key), fqn)
                    and isinstance(section.get('ros__parameters'), dict)):
                out.update(_flatten(section['ros__parameters']))
    return out


def _flatten(params: dict[str, typing.Any], prefix: str = '') -> dict[str, typing.Any]:
    out = {}
    for name, value in params.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f'{prefix}{name}.'))
        else:
            out[f'{prefix}{name}'] = value
    return out


def parameter_sources(names: typing.Iterable[str], fqn: str, node_name: str,
                      overridden: typing.Collection[str],
                      argv: typing.Sequence[str] | None,
                      in_process: typing.Collection[str] = ()) -> dict[str, str]:
    """
    Map each name to where its value came from: 'file PATH', COMMAND_LINE, DEFAULT, OVERRIDE.

    overridden: the names rclpy found an override for; argv: the arguments the process gave
    rclpy (None when not known); in_process: names given as Node(parameter_overrides=...).
    """
    found: dict[str, str] = {}
    for kind, value in ros_args_items(argv or ()):
        if kind == 'file':
            for name in file_values(value, fqn):
                found[name] = f'file {value}'
        else:
            name, sep, _ = value.partition(':=')
            target, colon, bare = name.rpartition(':')
            if colon and target not in (node_name, fqn, fqn.lstrip('/')):
                continue                      # -p other_node:name:=value
            if sep:
                found[bare if colon else name] = COMMAND_LINE
    out = {}
    for name in names:
        if name in in_process:
            out[name] = CONSTRUCTOR
        elif name not in overridden:
            out[name] = DEFAULT
        elif argv is not None and name in found:
            out[name] = found[name]
        else:
            out[name] = OVERRIDE
    return out


def params_files(argv: typing.Sequence[str] | None) -> list[str]:
    """Return the --params-file paths of the arguments, in order."""
    return [value for kind, value in ros_args_items(argv or ()) if kind == 'file']


def unmatched_files(argv: typing.Sequence[str] | None, fqn: str) -> list[tuple[str, list[str]]]:
    """
    (path, node keys) of each params file with sections, none of them for the node fqn.

    Such a file changes nothing for this node (e.g. keyed by a bare node name while the node
    runs in a namespace): worth a warning, since its limits silently do not apply.
    """
    out = []
    for path in params_files(argv):
        try:
            with open(path, encoding='utf-8') as fh:
                data = yaml.safe_load(fh) or {}
        except (OSError, yaml.YAMLError):
            continue
        if isinstance(data, dict) and data and not any(
                node_key_matches(str(key), fqn) for key in data):
            out.append((path, [str(key) for key in data]))
    return out
