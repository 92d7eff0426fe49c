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
Keep every stop: a ring buffer of serialized messages, written as a bag on each stop.

On each rising edge of the stop flag (after it was clear) an MCAP bag of the window
incident_pre_s before to incident_post_s after, with the disk use of all incidents bounded
(oldest removed first).

Only the recorder's own records decide what it removes: its ledger (LEDGER_NAME in the incident
folder) lists the incidents it wrote, in the order it wrote them, with each folder's inode. A
folder it did not write (planted, copied in, or from before the ledger) is never removed,
never counted against the bound and is reported; disk use is the blocks allocated
(st_blocks * 512, a sparse file counts what it really holds), and the incident just written is
never removed.
"""

from __future__ import annotations

import collections
import contextlib
import datetime
import errno
import json
import os
import pathlib
import re
import shutil
import stat
import time
import typing

from rosbags.rosbag2 import StoragePlugin, Writer

from ..bagio import BagError, TYPESTORE


class Sample(typing.NamedTuple):
    t_ns: int            # receipt time (node clock, ns): the bag's log time
    topic: str
    msgtype: str
    cdr: bytes           # the message as it came over the wire


class Incident(typing.NamedTuple):
    stop_ns: int
    due_ns: int          # write once the node clock passes this (stop + post)


class Recorder:
    """
    Pure: feed samples and stop flags with their times.

    `due(now)` says which incidents are ready; `window(incident)` the samples to write.
    """

    def __init__(self, pre_s: float, post_s: float) -> None:
        self.pre_ns, self.post_ns = int(pre_s * 1e9), int(post_s * 1e9)
        self.buffer: collections.deque[Sample] = collections.deque()
        self.pending: list[Incident] = []
        self.stopped: bool | None = None     # the start-up stop (no False before) is no incident

    def add(self, sample: Sample) -> None:
        self.buffer.append(sample)
        horizon = sample.t_ns - self.pre_ns - self.post_ns - 1_000_000_000
        while self.buffer and self.buffer[0].t_ns < horizon and not self._needed(
                self.buffer[0].t_ns):
            self.buffer.popleft()

    def _needed(self, t_ns: int) -> bool:
        return any(t_ns >= inc.stop_ns - self.pre_ns for inc in self.pending)

    def on_stop(self, stopped: bool, t_ns: int) -> Incident | None:
        """Open an incident on a rising edge after the flag was clear."""
        incident = None
        if stopped and self.stopped is False:
            incident = Incident(t_ns, t_ns + self.post_ns)
            self.pending.append(incident)
        self.stopped = stopped
        return incident

    def due(self, now_ns: int, flush: bool = False) -> list[Incident]:
        ready = [inc for inc in self.pending if flush or now_ns >= inc.due_ns]
        self.pending = [inc for inc in self.pending if inc not in ready]
        return ready

    def window(self, incident: Incident) -> list[Sample]:
        lo, hi = incident.stop_ns - self.pre_ns, incident.stop_ns + self.post_ns
        return [s for s in self.buffer if lo <= s.t_ns <= hi]


SAFE_NAME = re.compile(r'^incident_[0-9]{8}T[0-9]{6}\.[0-9]{3}Z_[A-Za-z0-9_-]{1,80}$')
"""Every name the recorder writes: digits, letters, '_', '-', one '.' (safe in a URL, a shell
and a page)."""


def incident_name(stop_ns: int, reason: str) -> str:
    """
    incident_20261212T221530.123Z_DET_BELOW_LIMIT-OMEGA_BELOW_LIMIT (UTC, filesystem-safe).

    The reason is cut to the safe alphabet [A-Za-z0-9_-] (SAFE_NAME).
    """
    when = datetime.datetime.fromtimestamp(stop_ns / 1e9, tz=datetime.timezone.utc)
    stamp = when.strftime('%Y%m%dT%H%M%S.') + f'{when.microsecond // 1000:03d}Z'
    safe = re.sub(r'[^A-Za-z0-9_]+', '-', reason).strip('-')[:80].strip('-') or 'UNKNOWN'
    return f'incident_{stamp}_{safe}'


def write_incident(folder: pathlib.Path, samples: typing.Sequence[Sample],
                   custom: dict[str, str]) -> pathlib.Path:
    """Write the samples as a rosbag2 MCAP bag (raw CDR as received, types from the typestore)."""
    if folder.exists():
        raise BagError(f'{folder} exists')
    try:
        with Writer(folder, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            for key, value in custom.items():
                writer.set_custom_data(key, value)
            conns: dict[tuple[str, str], typing.Any] = {}
            for s in sorted(samples, key=lambda s: s.t_ns):
                key = (s.topic, s.msgtype)
                if key not in conns:
                    conns[key] = writer.add_connection(s.topic, s.msgtype, typestore=TYPESTORE)
                writer.write(conns[key], s.t_ns, s.cdr)
    except Exception as err:  # noqa: BLE001 - report any writer failure as one error
        shutil.rmtree(folder, ignore_errors=True)
        raise BagError(f'cannot write incident {folder}: {err}') from err
    return folder


def folder_size(folder: pathlib.Path) -> int:
    """Bytes of the regular files directly in folder (lstat: a symlink counts as nothing)."""
    total = 0
    try:
        with os.scandir(folder) as it:
            for entry in it:
                info = entry.stat(follow_symlinks=False)
                if stat.S_ISREG(info.st_mode):
                    total += info.st_size
    except OSError:
        pass
    return total


def disk_use(folder: pathlib.Path) -> int:
    """
    Bytes folder really occupies: the blocks allocated (st_blocks * 512), itself and its files.

    Not the apparent size: a sparse file of 600 MB holding 8 KB counts 8 KB.
    """
    try:
        total = os.lstat(folder).st_blocks * 512
        with os.scandir(folder) as it:
            for entry in it:
                total += entry.stat(follow_symlinks=False).st_blocks * 512
    except OSError:
        pass
    return total


LEDGER_NAME = '.incident_ledger.json'
LEDGER_MAX_BYTES = 4 << 20


class Ledger:
    """
    The recorder's own record of the incidents it wrote: name -> order, time, device, inode.

    Kept in root/LEDGER_NAME (mode 0600, replaced atomically). An entry counts only while the
    folder of that name is a real directory with the inode recorded (a folder swapped in under
    the name is not the recorder's). An unreadable ledger is reported (`problem`) and read as
    empty: nothing is then removed, rather than something that may not be the recorder's.
    """

    def __init__(self, root: pathlib.Path) -> None:
        self.root = root
        self.path = root / LEDGER_NAME
        self.entries: dict[str, dict[str, int]] = {}
        self.problem = ''
        self.load()

    def load(self) -> None:
        """Read the ledger from disk ('' problem when fine or absent)."""
        self.entries, self.problem = {}, ''
        try:
            fd = os.open(self.path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except FileNotFoundError:
            return
        except OSError as err:
            self.problem = f'the incident ledger {self.path} cannot be opened: {err.strerror}'
            return
        try:
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode) or info.st_size > LEDGER_MAX_BYTES:
                raise ValueError('not a regular file of at most 4 MiB')
            data = json.loads(os.read(fd, LEDGER_MAX_BYTES + 1))
            entries = data['incidents']
            for name, entry in entries.items():
                keys = ('seq', 'written_ns', 'dev', 'ino')
                if not SAFE_NAME.match(name) or not all(isinstance(entry.get(k), int)
                                                        for k in keys):
                    raise ValueError(f'a bad entry {name[:80]!r}')
            self.entries = {n: {k: e[k] for k in ('seq', 'written_ns', 'dev', 'ino')}
                            for n, e in entries.items()}
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
            self.problem = (f'the incident ledger {self.path} is unreadable ({err}): no '
                            'incident is removed until it is repaired or removed')
        finally:
            os.close(fd)

    def save(self) -> None:
        """Write the ledger atomically (a temporary file, then rename); OSError when it fails."""
        tmp = self.root / f'{LEDGER_NAME}.{os.getpid()}.tmp'
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
        try:
            with os.fdopen(fd, 'w') as out:
                json.dump({'incidents': self.entries}, out, sort_keys=True)
                out.flush()
                os.fsync(out.fileno())
            os.replace(tmp, self.path)
        except OSError:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise

    def add(self, folder: pathlib.Path, written_ns: int | None = None) -> None:
        """Record folder as written by the recorder now (saved; OSError if that fails)."""
        info = os.lstat(folder)
        seq = 1 + max((e['seq'] for e in self.entries.values()), default=0)
        self.entries[folder.name] = {'seq': seq, 'dev': int(info.st_dev),
                                     'ino': int(info.st_ino),
                                     'written_ns': int(time.time_ns() if written_ns is None
                                                       else written_ns)}
        self.save()

    def forget(self, name: str) -> None:
        """Drop name (removed); saved when possible (a stale entry matches no folder anyway)."""
        if self.entries.pop(name, None) is not None:
            with contextlib.suppress(OSError):
                self.save()

    def owns(self, folder: pathlib.Path) -> bool:
        """Whether folder is one the recorder wrote: recorded, a real directory, same inode."""
        entry = self.entries.get(folder.name)
        if entry is None:
            return False
        try:
            info = os.lstat(folder)
        except OSError:
            return False
        return stat.S_ISDIR(info.st_mode) and (info.st_dev, info.st_ino) == \
            (entry['dev'], entry['ino'])

    def own_folders(self) -> list[pathlib.Path]:
        """Return the recorder's incidents on disk, oldest written first (its order, no clock)."""
        names = sorted(self.entries, key=lambda n: self.entries[n]['seq'])
        return [self.root / n for n in names if self.owns(self.root / n)]


def incident_folders(root: pathlib.Path) -> list[pathlib.Path]:
    """
    Return the incident folders in root, oldest first.

    Real directories (no symlinks) named incident_* with a metadata file.
    """
    out = []
    try:
        entries = list(os.scandir(root))
    except OSError:
        return out
    for entry in entries:
        if entry.name.startswith('incident_') and entry.is_dir(follow_symlinks=False):
            meta = os.path.join(entry.path, 'metadata.yaml')
            if os.path.isfile(meta) and not os.path.islink(meta):
                out.append(pathlib.Path(entry.path))
    return sorted(out, key=lambda f: f.name)


def foreign_folders(root: pathlib.Path, ledger: Ledger) -> list[str]:
    """Names in root that look like incidents (incident_*) but the recorder did not write."""
    try:
        names = sorted(e.name for e in os.scandir(root) if e.name.startswith('incident_'))
    except OSError:
        return []
    return [n for n in names if not ledger.owns(root / n)]


def listing(root: pathlib.Path) -> list[dict[str, typing.Any]]:
    """
    Return the incidents in root, newest first.

    Name, time (UTC), reason, size (all as found on disk: the page shows them as text), and
    `recorded`: whether the recorder's ledger holds it (false: planted or from elsewhere).
    """
    ledger = Ledger(root)
    out = []
    for folder in reversed(incident_folders(root)):
        recorded = ledger.owns(folder)
        if not SAFE_NAME.match(folder.name):          # not written by the recorder
            out.append({'name': folder.name, 'time': '?', 'reason': f'(not an incident name: '
                        f'{folder.name})', 'size_bytes': folder_size(folder),
                        'recorded': recorded})
            continue
        parts = folder.name.split('_', 2)
        when = parts[1] if len(parts) > 1 else ''
        out.append({'name': folder.name,
                    'time': f'{when[0:4]}-{when[4:6]}-{when[6:8]} {when[9:11]}:{when[11:13]}:'
                            f'{when[13:19]} UTC' if len(when) >= 19 else when,
                    'reason': parts[2].replace('-', '|') if len(parts) > 2 else '',
                    'size_bytes': folder_size(folder), 'recorded': recorded})
    return out


def _remove(folder: pathlib.Path, size: int, why: str, log: typing.Callable[[str], None],
            ledger: Ledger) -> None:
    shutil.rmtree(folder, ignore_errors=True)
    ledger.forget(folder.name)
    log(f'{why}: removed the oldest incident {folder.name} ({size / 1e6:.1f} MB on disk)')


def enforce_limit(root: pathlib.Path, max_bytes: int, log: typing.Callable[[str], None],
                  ledger: Ledger | None = None, keep: str = '') -> list[str]:
    """
    Remove the recorder's oldest incidents until its own fit in max_bytes; the names removed.

    Only incidents in the ledger (written by the recorder) are removed or counted, by the
    blocks they occupy; never `keep` (the incident just written) nor the newest one.
    """
    ledger = ledger if ledger is not None else Ledger(root)
    folders = ledger.own_folders()
    sizes = {f: disk_use(f) for f in folders}
    total = sum(sizes.values())
    removed = []
    candidates = [f for f in folders[:-1] if f.name != keep]
    while candidates and total > max_bytes:
        oldest = candidates.pop(0)
        _remove(oldest, sizes[oldest], 'incident_max_mb', log, ledger)
        total -= sizes[oldest]
        removed.append(oldest.name)
    return removed


def make_room(root: pathlib.Path, need_bytes: int, log: typing.Callable[[str], None],
              free: typing.Callable[[pathlib.Path], int] = lambda p: shutil.disk_usage(p).free,
              ledger: Ledger | None = None, keep: str = '') -> list[str]:
    """
    On a full disk, remove the recorder's oldest incidents until need_bytes are free.

    Return the names removed. A new incident is worth more than the oldest one; none is removed
    when removing all of the recorder's own would still not make room. Only the ledger's
    incidents (never `keep`, never a folder the recorder did not write).
    """
    ledger = ledger if ledger is not None else Ledger(root)
    removed: list[str] = []
    folders = [f for f in ledger.own_folders() if f.name != keep]
    if free(root) + sum(disk_use(f) for f in folders) < need_bytes:
        log(f'disk full: an incident of about {need_bytes / 1e6:.1f} MB cannot fit even '
            "with every older incident of this recorder's removed; none removed")
        return removed
    for oldest in folders:
        if free(root) >= need_bytes:
            break
        _remove(oldest, disk_use(oldest), 'disk full', log, ledger)
        removed.append(oldest.name)
    return removed


def is_disk_full(err: BaseException) -> bool:
    """Whether err, or an error it came from, is ENOSPC (or EDQUOT: a quota is a full disk)."""
    seen = set()
    while err is not None and id(err) not in seen:
        seen.add(id(err))
        if isinstance(err, OSError) and err.errno in (errno.ENOSPC, errno.EDQUOT):
            return True
        err = err.__cause__ or err.__context__
    return False


def estimated_size(samples: typing.Sequence[Sample]) -> int:
    """Bytes an incident of these samples needs on disk: data, MCAP framing, metadata."""
    return int(sum(len(s.cdr) + 64 for s in samples) * 1.2) + 256 * 1024
