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
Launch the monitor, its dashboard, its incident recorder (and the governor) as one group.

    ros2 launch pr_singularity_monitor singularity_monitor.launch.py namespace:=robot1 \
        monitor_params_file:=limits.yaml

Every topic and service name of the three nodes is relative, so a namespace moves the group
(/robot1/singularity/stop, ...). Each node reads the shipped params file of share/config/
unless an argument names another one; the files are keyed '/**', so they apply under any
namespace. ROS_AUTOMATIC_DISCOVERY_RANGE defaults to LOCALHOST (set only when unset).
Not run in this project's CI (the launch packages are not installable from PyPI here); a test
checks every package, executable, file and argument this file names.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'pr_singularity_monitor'
DISCOVERY_RANGE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'


def shipped(file: str) -> PathJoinSubstitution:
    """Return the path of a params file installed in share/pr_singularity_monitor/config."""
    return PathJoinSubstitution([FindPackageShare(PACKAGE), 'config', file])


def generate_launch_description() -> LaunchDescription:
    """Start the three nodes, under the optional namespace, each with its params file."""
    actions = [
        DeclareLaunchArgument(
            'namespace', default_value='',
            description='namespace of the group, e.g. robot1 (empty: the root namespace)'),
        DeclareLaunchArgument(
            'monitor_params_file', default_value=shipped('monitor.yaml'),
            description='params file of the monitor (the calibrate tool writes one)'),
        DeclareLaunchArgument(
            'dashboard_params_file', default_value=shipped('dashboard.yaml'),
            description='params file of the dashboard (host, port, reset)'),
        DeclareLaunchArgument(
            'incident_recorder_params_file', default_value=shipped('incident_recorder.yaml'),
            description='params file of the incident recorder'),
        DeclareLaunchArgument(
            'governor', default_value='false',
            description='true: also run the singularity governor (docs/governor.md)'),
        DeclareLaunchArgument(
            'governor_params_file', default_value=shipped('governor.yaml'),
            description="params file of the governor (its limits must be the monitor's)"),
    ]
    if DISCOVERY_RANGE not in os.environ:
        actions.append(SetEnvironmentVariable(DISCOVERY_RANGE, 'LOCALHOST'))
    namespace = LaunchConfiguration('namespace')
    actions += [
        Node(package=PACKAGE, executable='monitor', name='singularity_monitor',
             namespace=namespace, parameters=[LaunchConfiguration('monitor_params_file')],
             output='screen'),
        Node(package=PACKAGE, executable='dashboard', name='singularity_dashboard',
             namespace=namespace, parameters=[LaunchConfiguration('dashboard_params_file')],
             output='screen'),
        Node(package=PACKAGE, executable='incident_recorder', name='incident_recorder',
             namespace=namespace,
             parameters=[LaunchConfiguration('incident_recorder_params_file')],
             output='screen'),
        # the governor modifies the reference; the monitor stays the last line
        Node(package=PACKAGE, executable='governor', name='singularity_governor',
             namespace=namespace, parameters=[LaunchConfiguration('governor_params_file')],
             condition=IfCondition(LaunchConfiguration('governor')), output='screen'),
    ]
    return LaunchDescription(actions)
