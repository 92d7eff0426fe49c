"""The benchmark script runs and writes every field (timings are never asserted)."""

from __future__ import annotations

import json
import pathlib

from pr_singularity_monitor.cli import main

BAGS = pathlib.Path(__file__).resolve().parent.parent / "bags"


def test_bench_quick_writes_valid_json(tmp_path: pathlib.Path, capsys) -> None:
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--json", str(out), "--bags", str(BAGS)]) == 0
    data = json.loads(out.read_text())
    assert set(data) >= {"machine", "single_pose", "batch", "live", "forward", "offline"}
    assert {"cores", "cpu", "python", "numpy"} <= set(data["machine"])
    assert {"ours_us", "newton_warm_us", "scipy_root_cold_us", "ratio_vs_warm_p50",
            "max_abs_difference"} <= set(data["single_pose"])
    assert data["single_pose"]["max_abs_difference"] < 1e-6      # same indices, both methods
    assert {"vectorised_poses_per_s", "loop_poses_per_s", "ratio"} <= set(data["batch"])
    assert [r["rate_hz"] for r in data["live"]] == [120.0, 1000.0, 2000.0, 0.0]
    for r in data["live"]:
        assert {"sent", "received", "dropped", "latency_ms", "monitor_cpu_percent"} <= set(r)
        assert r["sent"] > 0
    assert {"ours_ms", "multistart_ms", "ratio_p50"} <= set(data["forward"])
    assert data["offline"]["bags"] == 15
    assert "machine:" in capsys.readouterr().out
