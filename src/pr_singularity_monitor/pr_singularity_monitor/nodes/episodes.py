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

"""Log a problem once when it starts and once when it ends, never once per message."""

from __future__ import annotations

import typing


class EpisodeLog:
    """Tracks named conditions; logs a warning on entry and an info line on exit."""

    def __init__(self, logger: typing.Any) -> None:
        self._logger = logger
        self._active: dict[str, bool] = {}

    # A003: `set` shadows the builtin as a method name only; it is the public call site of the
    # node in several modules, so it keeps its name.
    def set(self, key: str, active: bool, message: str = '',  # noqa: A003
            error: bool = False) -> None:
        """
        Mark key active or not; message is logged when it becomes active.

        At ERROR with error, else WARN.
        """
        was = self._active.get(key, False)
        if active and not was:
            # one call site per severity: rclpy refuses a call site whose severity changes
            if error:
                self._logger.error(message)
            else:
                self._logger.warning(message)
        elif was and not active:
            self._logger.info(f'{key}: cleared')
        self._active[key] = active

    def active(self, key: str) -> bool:
        return self._active.get(key, False)
