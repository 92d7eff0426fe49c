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
The reset token: created at first start (random, mode 0600), compared in constant time.

The token file is trusted only when nobody but the running user could have written or swapped
it: a regular file (no symlink, no FIFO or device), owned by the running user, mode 0600 or
stricter, in a directory that group and others cannot write.
"""

from __future__ import annotations

import hmac
import os
import pathlib
import secrets
import stat

MAX_TOKEN_BYTES = 4096


def ensure_private_dir(path: pathlib.Path) -> None:
    """
    Create path (and missing parents) mode 0700 whatever the umask.

    Refuse an existing one that group or others can write (PermissionError): they could swap
    the token file.
    """
    missing = []
    probe = path
    while not probe.exists():
        missing.append(probe)
        probe = probe.parent
    for folder in reversed(missing):
        os.mkdir(folder, 0o700)
        os.chmod(folder, 0o700)              # the umask may have removed bits, never adds any
    info = os.stat(path)
    if not stat.S_ISDIR(info.st_mode):
        raise NotADirectoryError(f'{path} is not a directory')
    if info.st_mode & 0o022:
        raise PermissionError(f'{path} is writable by group or others (mode '
                              f'{oct(stat.S_IMODE(info.st_mode))}); chmod go-w it')


def load_or_create(path: pathlib.Path) -> str:
    """
    Return the token in path; a new random one (mode 0600) when the file does not exist.

    Refused (OSError or ValueError, with the reason): a symlink, anything but a regular file,
    a file owned by another user, readable or writable by group or others, or in a directory
    group or others can write. The open never blocks (O_NONBLOCK: a FIFO is refused, not
    waited on) and never follows a symlink (O_NOFOLLOW).
    """
    ensure_private_dir(path.parent)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW
    try:
        fd = os.open(path, flags, 0o600)
    except FileExistsError:
        return _read_existing(path)
    try:
        os.fchmod(fd, 0o600)
        token = secrets.token_urlsafe(32)
        os.write(fd, (token + '\n').encode())
    finally:
        os.close(fd)
    return token


def _read_existing(path: pathlib.Path) -> str:
    if os.path.islink(path):
        raise PermissionError(f'{path} is a symlink; the token file must be a regular file')
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_NOCTTY)
    except OSError as err:
        raise PermissionError(f'{path}: cannot open it as a plain file ({err.strerror})') \
            from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise PermissionError(f'{path} is not a regular file')
        if info.st_uid != os.geteuid():
            raise PermissionError(f'{path} is owned by uid {info.st_uid}, not by the user '
                                  f'running the node (uid {os.geteuid()})')
        if info.st_mode & 0o077:
            raise PermissionError(f'{path} is readable or writable by others (mode '
                                  f'{oct(stat.S_IMODE(info.st_mode))}); chmod 600 it')
        data = os.read(fd, MAX_TOKEN_BYTES + 1)
    finally:
        os.close(fd)
    if len(data) > MAX_TOKEN_BYTES:
        raise ValueError(f'{path}: longer than {MAX_TOKEN_BYTES} bytes, not a token file')
    token = data.decode('utf-8', errors='replace').strip()
    if len(token) < 16:
        raise ValueError(f'{path}: the token is shorter than 16 characters')
    return token


def authorized(header: str | None, token: str) -> bool:
    """Check `Authorization: Bearer <token>` (the scheme in any case, RFC 7235), constant time."""
    scheme, _, credentials = (header or '').strip().partition(' ')
    if scheme.lower() != 'bearer' or not credentials.strip():
        return False
    return hmac.compare_digest(credentials.strip().encode(), token.encode())
