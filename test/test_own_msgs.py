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
Our messages under our own name (issue 28): pr_singularity_monitor_msgs, and the old name read.

Recordings made before the move name our status pr_msgs/msg/SingularityStatus (incident bags):
bagio registers that name too, with the same definition, and the recorder's reason finder reads
both. The CDR of a message does not carry its type name, so the bytes are the same.
"""

from __future__ import annotations

from pr_singularity_monitor import bagio
from pr_singularity_monitor.incidents.recorder import Sample
from pr_singularity_monitor.monitoring.decision import Reason
from pr_singularity_monitor.nodes.incident_recorder import incident_reason
from pr_singularity_monitor_msgs.msg import SingularityStatus
from rclpy.serialization import serialize_message


def test_both_names_of_our_status_are_known_to_the_bag_reader() -> None:
    types = bagio.TYPESTORE.types
    new = types['pr_singularity_monitor_msgs/msg/SingularityStatus']
    old = types['pr_msgs/msg/SingularityStatus']
    assert [f.name for f in new.__dataclass_fields__.values()] == \
        [f.name for f in old.__dataclass_fields__.values()]
    assert 'pr_msgs/msg/PROTS' in types                          # the builders' types stay


def test_an_old_incident_recording_still_names_its_stop() -> None:
    status = SingularityStatus(stop=True, latched_reason=int(Reason.DET_BELOW_LIMIT))
    cdr = bytes(serialize_message(status))
    for name in ('pr_singularity_monitor_msgs/msg/SingularityStatus',
                 'pr_msgs/msg/SingularityStatus'):
        samples = [Sample(1_000_000_000, '/singularity/status', name, cdr)]
        assert incident_reason(samples, 1_000_000_000) == 'DET_BELOW_LIMIT', name
    decoded = bagio.TYPESTORE.deserialize_cdr(cdr, 'pr_msgs/msg/SingularityStatus')
    assert decoded.stop and decoded.latched_reason == int(Reason.DET_BELOW_LIMIT)
