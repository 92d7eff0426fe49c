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

"""ament_python package: console entry points are installed under lib/<pkg> for `ros2 run`."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'pr_singularity_monitor'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={f'{PACKAGE}.kinematics': ['geometry.yaml'],
                  f'{PACKAGE}.dashboard': ['static/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config',
         [f'{PACKAGE}/kinematics/geometry.yaml', *glob('config/*.yaml')]),
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
        (f'share/{PACKAGE}', ['LICENSE']),
    ],
    install_requires=['setuptools'],
    # colcon's pytest step runs when pytest is a test dependency; pytest.ini in this folder
    # points it at the repository's suite (../../test).
    tests_require=['pytest'],
    extras_require={'test': ['pytest']},
    zip_safe=False,
    maintainer='pr-singularity-monitor maintainers',
    maintainer_email='maintainers@pr-singularity-monitor.org',
    description='Type II singularity monitor for the 3UPS+RPU knee-rehabilitation robot.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            # ROS nodes (`ros2 run pr_singularity_monitor <node>`).
            f'monitor = {PACKAGE}.nodes.monitor:main',
            f'replay = {PACKAGE}.nodes.replay:main',
            f'dashboard = {PACKAGE}.nodes.dashboard:main',
            f'incident_recorder = {PACKAGE}.nodes.incident_recorder:main',
            f'governor = {PACKAGE}.nodes.governor:main',
            # The offline tools, one entry: `ros2 run pr_singularity_monitor singularity_tools
            # <command>`, the same as `python -m pr_singularity_monitor <command>`.
            f'singularity_tools = {PACKAGE}.cli:main_entry',
        ],
    },
)
