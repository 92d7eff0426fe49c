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
One pr_msgs for both stacks: our interfaces carry the type hashes of the builders' ones.

Our built interfaces carry the type hashes of the builders' pr_4dof interfaces (expected
values kept as data, measured from their package built apart).
"""

from __future__ import annotations

import json
import pathlib

from ament_index_python.packages import get_package_share_directory

EXPECTED = json.loads((pathlib.Path(__file__).parent / 'data' / 'pr4dof_type_hashes.json')
                      .read_text())['type_hashes']


def test_all_eleven_type_hashes_equal_the_builders() -> None:
    share = pathlib.Path(get_package_share_directory('pr_msgs'))
    assert len(EXPECTED) == 11
    for type_name, expected in EXPECTED.items():
        _, kind, name = type_name.split('/')
        described = json.loads((share / kind / f'{name}.json').read_text())
        hashes = {t['type_name']: t['hash_string'] for t in described['type_hashes']}
        assert hashes[type_name] == expected, type_name


def test_the_builders_types_are_importable_and_sized_as_theirs() -> None:
    from pr_msgs.msg import PRArrayH, PRMat, PROTS
    from pr_msgs.srv import Trajectory

    ots = PROTS()
    assert len(ots.ots_ang) == 6 and isinstance(ots.ots, PRMat)
    assert len(PRArrayH().data) == 4
    assert Trajectory.Request().is_cart is False


def test_pr_msgs_holds_only_their_interfaces() -> None:
    """REP 144: our own messages are in our own package, not under the builders' name."""
    share = pathlib.Path(get_package_share_directory('pr_msgs'))
    names = ({p.stem for p in (share / 'msg').glob('*.msg')}
             | {p.stem for p in (share / 'srv').glob('*.srv')})
    assert names == {'PRArray', 'PRArrayH', 'PRBoolH', 'PRFloatH', 'PRForceState', 'PRMat',
                     'PRMatH', 'PRMocap', 'PROTS', 'PRState', 'Trajectory'}
    own = pathlib.Path(get_package_share_directory('pr_singularity_monitor_msgs'))
    own_names = {p.stem for p in (own / 'msg').glob('*.msg')}
    assert own_names == {'SingularityStatus', 'SingularityLimits', 'GovernorStatus'}
