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
Namespaces and parameter provenance.

Two monitor processes under /robot1 and /robot2 over DDS, each with its own params file
(different limits), state file and stop flag; the '/**' params keys; the start-up account of
where the limits came from; configuration errors through the ROS logger.
"""

from __future__ import annotations

import json
import pathlib
import subprocess
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from pr_singularity_monitor.bench.benchmarks import stop_process
from pr_singularity_monitor.kinematics import Robot
from pr_singularity_monitor.nodes import provenance
from pr_singularity_monitor.nodes.monitor import MonitorNode
from pr_singularity_monitor.nodes.qos import DIAGNOSTICS_QOS
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosutil import Probe, spin_for, spin_until, WAIT_S
from test_cli_indices import installed_tool
from test_nodes_processes import PATIENT_ARGS
import yaml

SAFE = np.array([0.1, 0.7, 0.0, 0.0])                 # |det_jd| 0.0209, Omega_min 2.67 deg
BETWEEN = np.array([0.0935, 0.7025, -0.0343, 0.0295])  # |det_jd| 0.0175, Omega_min 2.06 deg
LIMITS = {'robot1': (0.018, 1.5), 'robot2': (0.015, 1.4)}  # BETWEEN: a stop for robot1 only


def params_file(path: pathlib.Path, det: float, omega: float, **more) -> pathlib.Path:
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'det_jd_limit': det, 'omega_limit_deg': omega, **more}}}))
    return path


# --- provenance, pure ------------------------------------------------------------------

@pytest.mark.parametrize('key, fqn, matches', [
    ('/**', '/singularity_monitor', True),
    ('/**', '/robot1/singularity_monitor', True),
    ('singularity_monitor', '/singularity_monitor', True),
    ('singularity_monitor', '/robot1/singularity_monitor', False),   # the hazard of issue 20
    ('/robot1/singularity_monitor', '/robot1/singularity_monitor', True),
    ('/robot1/*', '/robot1/singularity_monitor', True),
    ('/robot1/*', '/robot2/singularity_monitor', False),
    ('/**/singularity_monitor', '/a/b/singularity_monitor', True),
    ('/**/singularity_monitor', '/a/b/mon2', False),
])
def test_params_file_keys_match_as_rcl_does(key: str, fqn: str, matches: bool) -> None:
    assert provenance.node_key_matches(key, fqn) is matches


def test_sources_follow_the_argument_order(tmp_path: pathlib.Path) -> None:
    first = params_file(tmp_path / 'a.yaml', 0.02, 2.0)
    second = params_file(tmp_path / 'b.yaml', 0.03, 3.0)
    names = ('det_jd_limit', 'omega_limit_deg', 'warn_margin')
    argv = ['monitor', '--ros-args', '--params-file', str(first), '-p', 'det_jd_limit:=0.04',
            '--params-file', str(second), '-p', 'omega_limit_deg:=4.0']
    got = provenance.parameter_sources(names, '/r/singularity_monitor', 'singularity_monitor',
                                       {'det_jd_limit', 'omega_limit_deg'}, argv)
    assert got == {'det_jd_limit': f'file {second}', 'omega_limit_deg': provenance.COMMAND_LINE,
                   'warn_margin': provenance.DEFAULT}
    other_node = ['x', '--ros-args', '-p', 'other:det_jd_limit:=0.05']
    assert provenance.parameter_sources(['det_jd_limit'], '/m', 'm', {'det_jd_limit'},
                                        other_node) == {'det_jd_limit': provenance.OVERRIDE}
    unknown = provenance.parameter_sources(names, '/m', 'm', {'det_jd_limit'}, None)
    assert unknown['det_jd_limit'] == provenance.OVERRIDE
    assert unknown['warn_margin'] == provenance.DEFAULT


def test_a_file_for_another_node_is_reported(tmp_path: pathlib.Path) -> None:
    legacy = tmp_path / 'legacy.yaml'
    legacy.write_text(yaml.safe_dump({'singularity_monitor': {'ros__parameters': {
        'det_jd_limit': 0.0234}}}))
    argv = ['--ros-args', '--params-file', str(legacy)]
    assert provenance.unmatched_files(argv, '/singularity_monitor') == []
    assert provenance.unmatched_files(argv, '/robot1/singularity_monitor') == [
        (str(legacy), ['singularity_monitor'])]


# --- in-process nodes ------------------------------------------------------------------

def test_a_namespaced_node_runs_on_its_files_limits(ros_context_factory,
                                                    tmp_path: pathlib.Path) -> None:
    path = params_file(tmp_path / 'limits.yaml', 0.0234, 2.2, calibration_source='bench 7')
    argv = ['--ros-args', '-r', '__ns:=/robot1', '-r', '__node:=mon2', '--params-file',
            str(path), '-p', 'warn_margin:=0.3', '-p', f'state_file:={tmp_path / "s.json"}']
    node = MonitorNode(context=ros_context_factory(argv), ros_argv=argv)
    try:
        assert node.get_fully_qualified_name() == '/robot1/mon2'
        assert (node.limits.det_jd_limit, node.limits.omega_limit_deg) == (0.0234, 2.2)
        assert node.limits.warn_margin == 0.3
        assert node.limit_sources == {
            'det_jd_limit': f'file {path}', 'omega_limit_deg': f'file {path}',
            'warn_margin': provenance.COMMAND_LINE, 'calibration_source': f'file {path}'}
        line = node._limits_provenance()
        assert f'det_jd_limit 0.0234 [file {path}]' in line and 'bench 7' in line
        assert node.status_pub.topic_name == '/robot1/singularity/status'
        assert node.stop_pub.topic_name == '/robot1/singularity/stop'
        assert node.diag_pub.topic_name == '/diagnostics'      # absolute, as diagnostic_updater
        assert node.pose_sub.topic_name == '/robot1/mocap/platform/pose'
    finally:
        node.destroy_node()


@pytest.mark.parametrize('file_last', [False, True])
def test_the_named_source_is_the_one_rcl_applied(ros_context_factory, tmp_path: pathlib.Path,
                                                 file_last: bool) -> None:
    """A params file and -p for one parameter: the last one wins in rcl, and is named."""
    path = params_file(tmp_path / 'limits.yaml', 0.03, 2.0)
    items = [['--params-file', str(path)], ['-p', 'det_jd_limit:=0.04']]
    argv = ['--ros-args', *(items[1] + items[0] if file_last else items[0] + items[1]),
            '-p', f'state_file:={tmp_path / "s.json"}']
    node = MonitorNode(context=ros_context_factory(argv), ros_argv=argv)
    try:
        if file_last:
            assert node.limits.det_jd_limit == 0.03
            assert node.limit_sources['det_jd_limit'] == f'file {path}'
        else:
            assert node.limits.det_jd_limit == 0.04
            assert node.limit_sources['det_jd_limit'] == provenance.COMMAND_LINE
    finally:
        node.destroy_node()


def test_a_bare_name_file_under_a_namespace_reads_default(ros_context_factory,
                                                          tmp_path: pathlib.Path) -> None:
    """The issue's hazard, now visible: the limits say 'default', and the file is warned of."""
    legacy = tmp_path / 'legacy.yaml'
    legacy.write_text(yaml.safe_dump({'singularity_monitor': {'ros__parameters': {
        'det_jd_limit': 0.0234}}}))
    argv = ['--ros-args', '-r', '__ns:=/robot1', '--params-file', str(legacy),
            '-p', f'state_file:={tmp_path / "s.json"}']
    node = MonitorNode(context=ros_context_factory(argv), ros_argv=argv)
    try:
        assert node.limits.det_jd_limit == 0.015
        assert node.limit_sources['det_jd_limit'] == provenance.DEFAULT
    finally:
        node.destroy_node()


def test_the_dashboard_and_the_recorder_move_with_the_namespace(
        ros_context_factory, tmp_path: pathlib.Path) -> None:
    """-r __ns:=/robot1 puts every name of the group under /robot1 (in the root: today's)."""
    from pr_singularity_monitor.nodes.dashboard import DashboardNode
    from pr_singularity_monitor.nodes.incident_recorder import IncidentRecorderNode

    def names(node) -> set[str]:
        return ({s.topic_name for s in node.subscriptions}
                | {node.resolve_service_name(c.srv_name) for c in node.clients})

    for ns, prefix in (('/robot1', '/robot1/'), ('/', '/')):
        context = ros_context_factory(['--ros-args', '-r', f'__ns:={ns}'])
        recorder = IncidentRecorderNode(context=context, parameter_overrides=[
            Parameter('incident_dir', value=str(tmp_path / 'incidents'))])
        dashboard = DashboardNode(context=context, parameter_overrides=[
            Parameter('port', value=0), Parameter('token_file', value=str(tmp_path / 't'))])
        try:
            assert recorder.stop_topic == f'{prefix}singularity/stop'
            assert recorder.status_topic == f'{prefix}singularity/status'
            assert f'{prefix}singularity/stop' in names(recorder)
            assert {f'{prefix}singularity/status', f'{prefix}singularity/stop',
                    '/diagnostics', f'{prefix}singularity/reset'} <= names(dashboard)
            assert recorder.diagnostics_topic == '/diagnostics'      # absolute in any namespace
            assert recorder.diag_pub.topic_name == '/diagnostics'
        finally:
            dashboard.destroy_node()
            recorder.destroy_node()


def test_a_legacy_absolute_record_entry_still_detects_its_stop(
        ros_context_factory, tmp_path: pathlib.Path) -> None:
    from pr_singularity_monitor.nodes.incident_recorder import IncidentRecorderNode

    context = ros_context_factory(['--ros-args', '-r', '__ns:=/robot1'])
    node = IncidentRecorderNode(context=context, parameter_overrides=[
        Parameter('incident_dir', value=str(tmp_path / 'incidents')),
        Parameter('record', value=['/singularity/stop=std_msgs/msg/Bool'])])
    try:
        assert node.stop_topic == '/singularity/stop'      # as written: absolute, not moved
    finally:
        node.destroy_node()


def test_in_process_overrides_are_named_so(ros_context, tmp_path: pathlib.Path) -> None:
    node = MonitorNode(context=ros_context, parameter_overrides=[
        Parameter('det_jd_limit', value=0.02), Parameter('state_file', value=str(tmp_path / 's'))])
    try:
        assert node.limit_sources['det_jd_limit'] == provenance.CONSTRUCTOR
        assert node.limit_sources['omega_limit_deg'] == provenance.DEFAULT
    finally:
        node.destroy_node()


def test_a_configuration_error_goes_through_the_nodes_ros_logger(tmp_path: pathlib.Path) -> None:
    """Write it to stderr, and to the ROS log file under the node's namespaced logger."""
    log_dir = tmp_path / 'log'
    env = dict(__import__('os').environ, ROS_LOG_DIR=str(log_dir))
    done = subprocess.run([str(installed_tool('monitor')), '--ros-args', '-r', '__ns:=/robot9',
                           '-p', 'input_profile:=bogus'], capture_output=True, text=True,
                          timeout=60, env=env, check=False)
    assert done.returncode == 1
    assert 'configuration error: input_profile must be one of' in done.stderr
    logged = ''.join(p.read_text() for p in log_dir.glob('*.log'))
    assert '[robot9.singularity_monitor]: configuration error: input_profile' in logged


# --- two monitors over DDS -------------------------------------------------------------

def start(ns: str, params: pathlib.Path) -> subprocess.Popen:
    return subprocess.Popen([str(installed_tool('monitor')), '--ros-args', '-r', f'__ns:=/{ns}',
                             *PATIENT_ARGS, '--params-file', str(params)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stream(executor, probes: dict, robot: Robot, poses: dict, seconds: float, until=None):
    """Live pose + joint-state pairs to each namespace's probe every 10 ms."""
    end = time.monotonic() + seconds
    q = {ns: robot.inverse(x)[0] for ns, x in poses.items()}
    while time.monotonic() < end and not (until is not None and until()):
        stamp = time.time_ns()
        for ns, probe in probes.items():
            probe.send_joints(q[ns], stamp)
            probe.send_pose(poses[ns], stamp)
        spin_for(executor, 0.01)


def test_two_namespaced_monitors_keep_their_own_limits_state_and_stop(
        ros_context, robot: Robot, tmp_path: pathlib.Path) -> None:
    files, states = {}, {}
    for ns, (det, omega) in LIMITS.items():
        states[ns] = tmp_path / f'{ns}_state.json'
        files[ns] = params_file(tmp_path / f'{ns}.yaml', det, omega,
                                state_file=str(states[ns]), calibration_source=f'{ns} bench')
    executor = SingleThreadedExecutor(context=ros_context)
    probes = {ns: Probe(ros_context, namespace=f'/{ns}') for ns in LIMITS}
    diagnostics = {ns: [] for ns in LIMITS}
    for ns, probe in probes.items():
        executor.add_node(probe)
        # /diagnostics is absolute: both monitors publish there, each status named by its node
        probe.create_subscription(
            DiagnosticArray, '/diagnostics',
            lambda msg, ns=ns: diagnostics[ns].append(msg) if any(
                s.name.startswith(f'/{ns}/') for s in msg.status) else None, DIAGNOSTICS_QOS)
    procs = {ns: start(ns, files[ns]) for ns in LIMITS}
    try:
        assert spin_until(executor, lambda: all(
            p.pose_pub.get_subscription_count() > 0 for p in probes.values()), WAIT_S)
        safe = {ns: SAFE for ns in LIMITS}

        def clear() -> bool:
            return all(p.last_stop() is False for p in probes.values())
        # PATIENT_ARGS: no stall can latch a stale stop, the start-up stops clear by themselves
        stream(executor, probes, robot, safe, WAIT_S, until=clear)
        assert clear(), {ns: p.status[-1].reason_text for ns, p in probes.items() if p.status}

        for probe in probes.values():
            probe.status.clear()
        stream(executor, probes, robot, {ns: BETWEEN for ns in LIMITS}, WAIT_S,
               until=lambda: probes['robot1'].last_stop() is True)
        # and on: each monitor has judged 30 of these poses at least (however late it ran)
        stream(executor, probes, robot, {ns: BETWEEN for ns in LIMITS}, WAIT_S,
               until=lambda: all(len(p.status) >= 30 for p in probes.values()))
        assert probes['robot1'].last_stop() is True
        assert probes['robot2'].last_stop() is False
        for ns, (det, omega) in LIMITS.items():
            limits = probes[ns].status[-1].limits
            assert (limits.det_jd_limit, limits.omega_limit_deg) == (det, omega), ns
        assert json.loads(states['robot1'].read_text())['stopped'] is True
        assert json.loads(states['robot2'].read_text())['stopped'] is False

        assert spin_until(executor, lambda: all(diagnostics.values()), WAIT_S)
        for ns in LIMITS:
            status = diagnostics[ns][-1].status[0]
            assert status.name == f'/{ns}/singularity_monitor: Type II singularity'
            values = {kv.key: kv.value for kv in status.values}
            assert values['det_jd_limit'] == str(LIMITS[ns][0])
            assert values['det_jd_limit_from'] == f'file {files[ns]}'
            assert values['calibration_source'] == f'{ns} bench'
        root = probes['robot1'].get_publishers_info_by_topic('/singularity/status')
        assert root == []                  # nothing left on the root namespace's names
    finally:
        for proc in procs.values():
            stop_process(proc)
        executor.shutdown()
        for probe in probes.values():
            probe.destroy_node()
    for ns, proc in procs.items():
        out = proc.stdout.read()
        assert f'det_jd_limit {LIMITS[ns][0]} [file {files[ns]}]' in out, out[-2000:]


def test_a_diagnostics_status_belongs_to_the_namespace_its_name_says() -> None:
    from pr_singularity_monitor.nodes.monitor import in_namespace
    name = '/robot1/singularity_monitor: Type II singularity'
    assert in_namespace(name, '/robot1') and in_namespace(name, '/robot1/')
    assert not in_namespace(name, '/') and not in_namespace(name, '/robot2')
    assert not in_namespace('/robot1/arm/singularity_monitor: x', '/robot1')   # below, not in
    assert in_namespace('/singularity_monitor: Type II singularity', '/')
    assert not in_namespace('singularity_monitor: forged, no namespace', '/')
