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
The reset token file's edge cases (issue 19, finding 13).

Another owner, a symlink, a FIFO (refused without blocking), a directory others can write,
creation under umask 000.
"""

from __future__ import annotations

import os
import stat
import threading

from pr_singularity_monitor.dashboard import auth
from pr_singularity_monitor.errors import ConfigError
from pr_singularity_monitor.nodes.dashboard import DashboardNode
import pytest
from rosutil import overrides

ROOT = os.geteuid() == 0


def good_token(path) -> None:
    path.write_text('x' * 40 + '\n')
    os.chmod(path, 0o600)


@pytest.mark.skipif(not ROOT, reason='chown to another user needs root (CI runs as root)')
def test_a_file_owned_by_another_user_is_refused(tmp_path) -> None:
    path = tmp_path / 'token'
    good_token(path)
    os.chown(path, 65534, 65534)
    with pytest.raises(PermissionError, match='owned by uid 65534'):
        auth.load_or_create(path)


def test_a_symlink_to_a_0600_file_is_refused(tmp_path) -> None:
    target = tmp_path / 'other'
    good_token(target)
    link = tmp_path / 'token'
    link.symlink_to(target)
    with pytest.raises(PermissionError, match='symlink'):
        auth.load_or_create(link)
    dangling = tmp_path / 'dangling'
    dangling.symlink_to(tmp_path / 'nowhere')              # nor created through a link
    with pytest.raises(OSError):
        auth.load_or_create(dangling)
    assert not (tmp_path / 'nowhere').exists()


def test_a_fifo_is_refused_without_blocking(tmp_path) -> None:
    path = tmp_path / 'token'
    os.mkfifo(path, 0o600)
    outcome: list = []

    def load() -> None:
        try:
            auth.load_or_create(path)
            outcome.append('accepted')
        except (OSError, ValueError) as err:
            outcome.append(err)
    worker = threading.Thread(target=load, daemon=True)
    worker.start()
    worker.join(timeout=10)
    if worker.is_alive():                                   # unblock it: open the write end
        fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
        pytest.fail('loading a FIFO as the token file blocked')
    assert isinstance(outcome[0], PermissionError) and 'regular file' in str(outcome[0])


def test_other_special_files_are_refused(tmp_path) -> None:
    (tmp_path / 'dir').mkdir(mode=0o700)
    with pytest.raises(PermissionError):
        auth.load_or_create(tmp_path / 'dir')


@pytest.mark.parametrize('mode', [0o640, 0o604, 0o620, 0o602])
def test_a_file_others_can_read_or_write_is_refused(tmp_path, mode) -> None:
    path = tmp_path / 'token'
    good_token(path)
    os.chmod(path, mode)
    with pytest.raises(PermissionError):
        auth.load_or_create(path)


@pytest.mark.parametrize('mode', [0o777, 0o770, 0o703, 0o1777])
def test_a_directory_others_can_write_is_refused(tmp_path, mode) -> None:
    folder = tmp_path / 'shared'
    folder.mkdir()
    good_token(folder / 'token')
    os.chmod(folder, mode)
    with pytest.raises(PermissionError, match='writable by group or others'):
        auth.load_or_create(folder / 'token')


def test_the_directory_is_created_0700_whatever_the_umask(tmp_path) -> None:
    old = os.umask(0)
    try:
        path = tmp_path / 'a' / 'b' / 'token'
        token = auth.load_or_create(path)
    finally:
        os.umask(old)
    assert len(token) >= 32
    for folder in (tmp_path / 'a', tmp_path / 'a' / 'b'):
        assert stat.S_IMODE(folder.stat().st_mode) == 0o700, folder
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert auth.load_or_create(path) == token


def test_the_node_refuses_a_bad_token_file_with_a_config_error(ros_context, tmp_path) -> None:
    target = tmp_path / 'other'
    good_token(target)
    (tmp_path / 'link').symlink_to(target)
    with pytest.raises(ConfigError, match='token_file'):
        DashboardNode(context=ros_context, parameter_overrides=overrides({
            'port': 0, 'token_file': str(tmp_path / 'link')}))
