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
Fail-safety measurements: fault-detection latency and the false-stop rate.

Fault-detection latency per injected fault (with the default and with relaxed timeouts) and
the false-stop rate of a monitor on a safe live stream.

Both run real nodes; the numbers depend on this machine's scheduling and are reported, never
asserted (the fault tests assert the bounds with the relaxed profile).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
import typing

from ..faults.cases import CASES, PROFILES, run_case
from ..monitoring.decision import Reason, reason_text


def fault_table(bag: str, profiles: typing.Sequence[str] = ('default', 'relaxed')) -> list[dict]:
    """One row per (fault case, monitor parameter profile)."""
    rows = []
    for profile in profiles:
        for case in CASES:
            result = run_case(bag, case, PROFILES[profile])
            before = [s for s, t in zip(result.run.statuses, result.run.status_rx)
                      if result.first_fault_sent is not None and t < result.first_fault_sent]
            rows.append({
                'profile': profile, 'fault': case.name, 'spec': case.spec,
                'stopped_before_fault': bool(before and before[-1].stop),
                'latency_ms': None if result.latency_s is None else 1e3 * result.latency_s,
                'bound_ms': 1e3 * case.bound_s, 'reason': reason_text(result.stop_reason),
                'statuses': len(result.run.statuses), 'poses_sent': result.poses_sent})
    return rows


def false_stop_rate(duration_s: float, monitor_args: typing.Sequence[str] = (),
                    rate_hz: float = 120.0, log: str | None = None) -> dict[str, typing.Any]:
    """
    Measure false stops on a safe live stream into a monitor process.

    The stream: poses + joint states at rate_hz, stamped now, into a monitor process with its
    defaults (plus monitor_args). Every stop is a false stop: it is counted with its reasons, then
    cleared with /singularity/reset as soon as the monitor accepts it. log: a file for the
    monitor's warnings (what each stop was).
    """
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger

    from pr_singularity_monitor_msgs.msg import SingularityStatus

    from ..nodes.monitor import RESET_SERVICE, STATUS_TOPIC, STOP_TOPIC
    from ..nodes.qos import STATUS_QOS, STOP_QOS
    from .benchmarks import _tool_dir, stop_process

    sink = open(log, 'w') if log else subprocess.DEVNULL   # noqa: SIM115 (closed below)
    state_dir = tempfile.TemporaryDirectory(prefix='pr-monitor-bench-')
    monitor = subprocess.Popen([str(_tool_dir() / 'monitor'), '--ros-args', *monitor_args,
                                '-p', f'state_file:={state_dir.name}/state.json',
                                '--log-level', 'warn' if log else 'error'],
                               stdout=sink, stderr=sink)
    context = Context()
    rclpy.init(context=context)
    probe = rclpy.create_node('false_stop_probe', context=context)
    state = {'stop': None, 'latched': 0}
    stops: list[dict] = []

    def on_stop(msg: typing.Any) -> None:
        if msg.data and state['stop'] is False:
            stops.append({'t_s': time.monotonic() - start, 'reason': ''})
        state['stop'] = msg.data

    def on_status(msg: typing.Any) -> None:
        if msg.stop and stops and not stops[-1]['reason']:
            stops[-1]['reason'] = reason_text(Reason(msg.latched_reason))
            stops[-1]['text'] = msg.reason_text

    probe.create_subscription(Bool, STOP_TOPIC, on_stop, STOP_QOS)
    probe.create_subscription(SingularityStatus, STATUS_TOPIC, on_status, STATUS_QOS)
    client = probe.create_client(Trigger, RESET_SERVICE)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    start = time.monotonic()
    publisher = subprocess.Popen([sys.executable, '-m', 'pr_singularity_monitor.bench.benchmarks',
                                  'publish', str(rate_hz), str(duration_s)],
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    resets = 0
    pending = None
    next_try = 0.0
    try:
        while publisher.poll() is None and time.monotonic() - start < duration_s + 30:
            executor.spin_once(timeout_sec=0.01)
            now = time.monotonic()
            if state['stop'] and pending is None and now >= next_try and client.service_is_ready():
                pending = client.call_async(Trigger.Request())
                next_try = now + 0.25
            if pending is not None and pending.done():
                resets += bool(pending.result() and pending.result().success)
                pending = None
    finally:
        stop_process(monitor)
        executor.shutdown()
        probe.destroy_node()
        context.try_shutdown()
        if log:
            sink.close()
        state_dir.cleanup()
    # Stops after the stream ended (the publisher's exit) are not false stops.
    false = [s for s in stops if s['t_s'] < duration_s]
    return {'duration_s': duration_s, 'rate_hz': rate_hz, 'monitor_args': list(monitor_args),
            'false_stops': len(false), 'per_minute': len(false) / (duration_s / 60.0),
            'resets_accepted': resets, 'stops': false}
