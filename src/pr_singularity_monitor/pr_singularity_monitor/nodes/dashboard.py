"""The dashboard node: subscribes to the monitor's status, stop and /diagnostics, serves the
operator's page on 127.0.0.1:8080 (dashboard/), and relays a reset only with the token."""

from __future__ import annotations

import pathlib
import threading
import typing

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from pr_msgs.msg import SingularityStatus

from ..dashboard import auth, server
from ..dashboard.state import DashboardState, status_fields
from ..errors import ConfigError
from ..incidents import recorder
from ..monitoring import persist
from .monitor import (DIAGNOSTIC_SUFFIX, DIAGNOSTICS_TOPIC, RESET_SERVICE, STATUS_TOPIC,
                      STOP_TOPIC)
from .parameters import ParameterSpec, declare_all
from .qos import DIAGNOSTICS_QOS, STATUS_QOS, STOP_QOS
from .runner import run_node

NODE_NAME = "singularity_dashboard"
RESET_TIMEOUT_S = 5.0

PARAMETERS = (
    ParameterSpec("host", "127.0.0.1",
                  "address to serve on; 127.0.0.1 = this computer only (see the security model)"),
    ParameterSpec("port", 8080, "TCP port (0 = any free port, logged)", 0, 65535),
    ParameterSpec("allow_reset", False,
                  "let the page's reset button call /singularity/reset (with the token)"),
    ParameterSpec("token_file", "",
                  "reset token file, created at first start (random, mode 0600); empty = "
                  "$ROS_HOME/pr_singularity_monitor/dashboard_token"),
    ParameterSpec("stale_after_s", 0.5,
                  "show NO DATA when no status came for this long (s)", 0.01, 60.0),
    ParameterSpec("incident_dir", "",
                  "incident bags to list; empty = $ROS_HOME/pr_singularity_monitor/incidents"),
)


class DashboardNode(Node):
    def __init__(self, **kwargs: typing.Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_all(self, PARAMETERS)
        self.state = DashboardState(stale_after_s=p["stale_after_s"])
        token_path = (pathlib.Path(p["token_file"]) if p["token_file"]
                      else persist.state_dir() / "dashboard_token")
        try:
            token_path.parent.mkdir(parents=True, exist_ok=True)
            token = auth.load_or_create(token_path)
        except (OSError, ValueError) as err:
            raise ConfigError(f"token_file: {err}") from err
        self.incident_root = (pathlib.Path(p["incident_dir"]) if p["incident_dir"]
                              else persist.state_dir() / "incidents")
        self.create_subscription(SingularityStatus, STATUS_TOPIC,
                                 lambda m: self.state.on_status(status_fields(m)), STATUS_QOS)
        self.create_subscription(Bool, STOP_TOPIC, lambda m: self.state.on_stop(m.data),
                                 STOP_QOS)
        self.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self.on_diagnostics,
                                 DIAGNOSTICS_QOS)
        self.reset_client = self.create_client(Trigger, RESET_SERVICE)
        backend = server.Backend(self.state, self.call_reset, p["allow_reset"], token,
                                 lambda: recorder.listing(self.incident_root), self.incident_path,
                                 self.get_logger().info)
        try:
            self.http = server.make_server(p["host"], p["port"], backend)
        except OSError as err:
            raise ConfigError(f"cannot serve on {p['host']}:{p['port']}: {err}") from err
        self.port = self.http.server_address[1]
        server.serve_in_thread(self.http)
        self.get_logger().info(
            f"dashboard on http://{p['host']}:{self.port}/ (reset "
            f"{'allowed with the token in ' + str(token_path) if p['allow_reset'] else 'disabled'})")

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith(DIAGNOSTIC_SUFFIX):
                self.state.on_diagnostics({kv.key: kv.value for kv in status.values})

    def incident_path(self, name: str) -> pathlib.Path | None:
        folder = self.incident_root / name
        return folder if name.startswith("incident_") and (folder / "metadata.yaml").is_file() \
            else None

    def call_reset(self) -> tuple[bool, str]:
        """From an HTTP thread: call the monitor's reset and wait for its answer."""
        if not self.reset_client.wait_for_service(timeout_sec=1.0):
            return False, "the monitor's reset service is not available"
        done = threading.Event()
        future = self.reset_client.call_async(Trigger.Request())
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(RESET_TIMEOUT_S):
            future.cancel()
            return False, f"the monitor did not answer within {RESET_TIMEOUT_S} s"
        result = future.result()
        return bool(result.success), str(result.message)

    def destroy_node(self) -> None:
        self.http.shutdown()
        self.http.server_close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """`ros2 run pr_singularity_monitor dashboard`; exit 1 on bad configuration."""
    return run_node(NODE_NAME, DashboardNode, args,
                    executor=lambda: MultiThreadedExecutor(num_threads=2))
