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
The latch state on disk, so that a restart (or a crash and respawn) never clears a stop.

Written atomically (temporary file in the same folder, fsync, rename, fsync of the folder): a
reader sees the old state or the new one, never half a file. One latch, one owner: the monitor
that uses a state file holds an exclusive lock on `<file>.lock` (StateLock) for as long as it runs,
and watches the file it wrote (Written) so that a file deleted, replaced or altered by anyone else
is noticed and rewritten. The file carries the digest of the build and the limits it was written
for (identity_digest): a file for another robot is never a clean start. Pure file I/O, no ROS.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import math
import os
import pathlib
import socket
import stat
import tempfile
import time
import typing

FORMAT = 'pr_singularity_monitor/latch-state'
VERSION = 3
"""Version 3 adds `identity_digest`, version 2 `armed`; older files are still read: without a
digest they cannot say which robot they belong to, so the monitor holds them as a latched stop
(a version-1 NO_DATA-only stop counts as the start-up stop, as version 1 wrote it)."""


class LatchState(typing.NamedTuple):
    stopped: bool
    latched_reason: int                     # decision.Reason bits
    assembly_mode_sign: int                 # +1, -1 or 0 (not known)
    branch_pose: tuple[float, ...] | None   # x, z (m), theta, psi (rad) of the tracked branch
    armed: bool = True                      # False: the start-up stop, which nothing latched
    identity_lost: bool = False             # encoders: only accept_assembly_mode seeds again
    identity_digest: str = ''               # the build and limits it was written for


def state_dir(ros_home: str | None = None) -> pathlib.Path:
    """$ROS_HOME/pr_singularity_monitor, ROS_HOME defaulting to ~/.ros: this project's state."""
    home = ros_home or os.environ.get('ROS_HOME') or os.path.join(os.path.expanduser('~'), '.ros')
    return pathlib.Path(home) / 'pr_singularity_monitor'


def default_path(node_name: str, ros_home: str | None = None) -> pathlib.Path:
    """
    Return the state file's path for a fully qualified node name.

    $ROS_HOME/pr_singularity_monitor/<namespace>/<node name>.json
    (/robot1/singularity_monitor -> robot1/singularity_monitor.json): two monitors in different
    namespaces never share a latch. A bare name stays at the top of the folder.
    """
    parts = [part for part in node_name.split('/') if part]
    if not parts or any(part in ('.', '..') for part in parts):
        raise ValueError(f'not a node name: {node_name!r}')
    return state_dir(ros_home).joinpath(*parts[:-1], f'{parts[-1]}.json')


def load(path: pathlib.Path) -> tuple[LatchState | None, str]:
    """
    Load the state: (state, '') from the file, (None, '') when it does not exist.

    (None, why) when it cannot be read or makes no sense: the caller treats the last case as
    latched.
    """
    try:
        text = _read_regular(path)
    except FileNotFoundError:
        return None, ''
    except OSError as err:
        return None, f'cannot read {path}: {err}'
    except ValueError as err:                  # not UTF-8 (UnicodeDecodeError)
        return None, f'{path} is corrupt: {err}'
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicates)
        if not isinstance(data, dict):
            raise ValueError('not a JSON object')
        if data.get('format') != FORMAT or data.get('version') not in (1, 2, VERSION):
            raise ValueError(f'not a version-1 to -{VERSION} {FORMAT} file')
        stopped, reason, sign = data['stopped'], data['latched_reason'], data['assembly_mode_sign']
        branch = data['branch_pose']
        if not isinstance(stopped, bool) or not isinstance(reason, int) or reason < 0:
            raise ValueError('stopped / latched_reason have wrong types')
        if reason >= 1 << 16:
            raise ValueError(f'latched_reason {reason} has bits no reason has')
        if sign not in (-1, 0, 1):
            raise ValueError(f'assembly_mode_sign {sign!r} is not -1, 0 or 1')
        if branch is not None:
            if (not isinstance(branch, list) or len(branch) != 4
                    or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in branch)):
                raise ValueError('branch_pose is not 4 finite numbers')
            branch = tuple(float(v) for v in branch)
        digest = data.get('identity_digest', '') if data['version'] >= 3 else ''
        if not isinstance(digest, str):
            raise ValueError('identity_digest is not a string')
        if data['version'] == 1:
            armed = not (stopped and reason == 64)     # version 1: NO_DATA alone = start-up
        else:
            armed = data['armed']
            if not isinstance(armed, bool):
                raise ValueError('armed is not true or false')
            if not armed and (not stopped or reason != 64):
                # only the start-up stop (NO_DATA, nothing judged) is written unarmed
                raise ValueError('armed is false with a state no start-up has')
        lost = data.get('identity_lost', False)
        if not isinstance(lost, bool):
            raise ValueError('identity_lost is not true or false')
        return LatchState(stopped, reason, sign, branch, armed, lost, digest), ''
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as err:
        return None, f'{path} is corrupt: {err}'


def _no_duplicates(pairs: list[tuple[str, typing.Any]]) -> dict[str, typing.Any]:
    """JSON object hook: a key given twice (which one would count?) makes the file corrupt."""
    out: dict[str, typing.Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f'key {key!r} appears twice')
        out[key] = value
    return out


def _read_regular(path: pathlib.Path) -> str:
    """
    Read a state file that must be one regular file with one name.

    Opened without blocking (a FIFO planted at the path would hang the start otherwise); a
    file that is no regular file, or that has another name too (a hard link: another monitor
    could use it under that name), is refused with OSError.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise OSError(f'{path} is not a regular file')
        if st.st_nlink > 1:
            raise OSError(f'{path} has {st.st_nlink} hard links: another name of it could be '
                          "another monitor's state file")
        with os.fdopen(os.dup(fd), 'r', encoding='utf-8') as f:
            return f.read(1 << 20)
    finally:
        os.close(fd)


def resolve(path: pathlib.Path) -> pathlib.Path:
    """
    Return the state file's real path (symlinks resolved).

    Two monitors that name one file through a symlink then lock the same lock file, and a save
    (a rename) replaces the file itself, not the link.
    """
    return pathlib.Path(os.path.realpath(path))


def make_dirs(folder: pathlib.Path) -> None:
    """
    Create folder and its missing parents as 0755 whatever the umask allows beyond that.

    Never group- or other-writable (the dashboard refuses a token in such a folder, and a latch
    that others can rewrite is no latch).
    """
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    for part in reversed(missing):
        try:
            part.mkdir(mode=0o755)
        except FileExistsError:
            continue
        os.chmod(part, 0o755)


def save(path: pathlib.Path, state: LatchState) -> int:
    """Replace the file atomically and return its inode; raises OSError when it cannot."""
    make_dirs(path.parent)
    payload = {'format': FORMAT, 'version': VERSION, 'stopped': state.stopped,
               'latched_reason': int(state.latched_reason),
               'assembly_mode_sign': int(state.assembly_mode_sign),
               'branch_pose': None if state.branch_pose is None else list(state.branch_pose),
               'armed': bool(state.armed),
               'identity_lost': bool(state.identity_lost),
               'identity_digest': state.identity_digest,
               'written_unix_s': time.time()}
    fd, tmp = tempfile.mkstemp(prefix=f'.{path.name}.', dir=path.parent)
    try:
        with os.fdopen(fd, 'w', encoding='utf-8') as f:
            json.dump(payload, f)
            f.flush()
            os.fsync(f.fileno())
            inode = os.fstat(f.fileno()).st_ino
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
    return inode


def identity_digest(numbers: typing.Mapping[str, typing.Any]) -> str:
    """
    Return a short SHA-256 digest of a build and its limits (name -> number or numbers).

    repr() of a float is exact and the same on every IEEE 754 machine, so the digest changes
    only when a value does.
    """
    text = json.dumps({k: [repr(float(v)) for v in (n if isinstance(n, (list, tuple)) else [n])]
                       for k, n in sorted(numbers.items())}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class StateFileInUse(RuntimeError):
    """Another live process holds the state file's lock."""


class StateLock:
    """
    The exclusive lock (flock) of one state file, held by the monitor that uses it.

    On `<state file>.lock`, a file that is never deleted (deleting a lock file races), holding
    the owner's identity for the error of a second monitor. flock locks belong to the open file:
    the kernel drops them when the process dies (SIGKILL included), and a second lock in the same
    process conflicts too.
    """

    def __init__(self, path: pathlib.Path) -> None:
        self.path = path.with_name(path.name + '.lock')
        self._fd: int | None = None
        self._owner = ''

    def acquire(self, owner: str) -> None:
        """Take the lock or raise StateFileInUse naming the holder; OSError if it cannot."""
        state = self.path.with_name(self.path.name[:-len('.lock')])
        with contextlib.suppress(FileNotFoundError):
            st = os.stat(state)
            links = st.st_nlink
            if stat.S_ISREG(st.st_mode) and links > 1:
                raise StateFileInUse(
                    f'state file {state} has {links} hard links: under another name it can be '
                    "another monitor's state file; give this monitor a file of its own")
        make_dirs(self.path.parent)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = os.pread(fd, 4096, 0).decode('utf-8', 'replace').strip()
            finally:
                os.close(fd)
            raise StateFileInUse(
                f'state file {self.path.with_suffix("")} is in use by another monitor '
                f"({holder or 'holder unknown'}): two monitors must not share one latch; give "
                'this one another node name, namespace or state_file') from None
        except BaseException:
            os.close(fd)
            raise
        os.ftruncate(fd, 0)
        os.pwrite(fd, f'{owner}, pid {os.getpid()} on {socket.gethostname()}\n'.encode(), 0)
        self._fd = fd
        self._owner = owner

    def held(self) -> str:
        """
        Return '' while the lock file at the path is the one locked here, else what happened.

        A lock file deleted or replaced by anyone would let a second monitor take a lock of its
        own: it is taken again at once, and if another process holds the new one, that is said.
        """
        if self._fd is None:
            return ''
        try:
            same = os.stat(self.path).st_ino == os.fstat(self._fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return ''
        old, self._fd = self._fd, None
        try:
            self.acquire(self._owner)
        except StateFileInUse as err:
            os.close(old)
            return f'the lock file was replaced and is held by another process: {err}'
        except OSError as err:
            self._fd = old
            return f'the lock file was removed and cannot be made again: {err}'
        os.close(old)
        return ''

    def release(self) -> None:
        if self._fd is not None:
            fd, self._fd = self._fd, None
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)


class Written:
    """
    What this process last wrote to the state file, to notice anyone else's change.

    The file's inode, size, modification and change times after each save: a deleted, replaced
    (another inode) or altered (other size or times; a hard link changes the change time) file
    differs.
    """

    def __init__(self, path: pathlib.Path) -> None:
        self.path = path
        self._stat: tuple[int, int, int, int] | None = None

    def record(self, inode: int) -> None:
        """Remember the file just written (inode: what save returned)."""
        st = os.stat(self.path)
        if st.st_ino != inode:
            # replaced between our rename and this stat: not ours; the next watch rewrites it
            self._stat = (inode, -1, -1, -1)
            return
        self._stat = (st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)

    def changed(self) -> str:
        """Return '' while the file is as written, else what happened to it."""
        if self._stat is None:
            return ''
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return 'deleted'
        except OSError as err:
            return f'cannot be read ({err.strerror})'
        if st.st_ino != self._stat[0]:
            return 'replaced by another file'
        if (st.st_size, st.st_mtime_ns, st.st_ctime_ns) != self._stat[1:]:
            # ctime: no one can set it back (utime sets mtime only), so an edit that keeps
            # size and modification time is seen too; so is a new hard link
            return 'altered'
        return ''
