"""``hexsim run`` / ``hexsim summary`` on the oscillator system; Ctrl-C on the real command."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from orchestrator.cli import main
from orchestrator.results import read_meta

SCEN = """
name = "osc"
system = "{ssp}"
duration = {duration}
step = 0.01
algorithm = "jacobi"
[output]
variables = ["mass1.x", "spring.*"]
"""


def write_scen(tmp_path, ssp, duration=2.0):
    p = tmp_path / "osc.toml"
    p.write_text(SCEN.format(ssp=ssp, duration=duration))
    return p


def test_run_and_summary(osc_ssp, tmp_path, capsys):
    out = tmp_path / "r.h5"
    rc = main(["run", str(write_scen(tmp_path, osc_ssp)), "--out", str(out), "--duration", "1.5",
               "--no-progress"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "scenario osc: 1.5 s simulated, complete" in text and str(out) in text
    assert main(["summary", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    keys = {"flap_power_W", "wec_power_W", "turbine_power_W", "pitch_max_deg", "roll_max_deg",
            "tower_stress_mean_Pa", "tower_stress_max_Pa", "duration_s", "wall_time_s",
            "realtime_factor", "complete"}
    assert keys <= set(s)
    assert s["complete"] is True and s["duration_s"] == pytest.approx(1.5)
    assert s["flap_power_W"] == [None, None, None]  # not this system's variables
    assert s["realtime_factor"] > 1


def test_bad_scenario_exit_2(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("duration = -1\nstep = 0\n")
    assert main(["run", str(p), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "duration: must be > 0" in err and "step: must be > 0" in err


def test_sigint_leaves_incomplete_readable_file(osc_ssp, tmp_path):
    scen = write_scen(tmp_path, osc_ssp, duration=3000.0)  # ~10 s of work, killed after ~2 s
    out = tmp_path / "killed.h5"
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    proc = subprocess.Popen(
        [sys.executable, "-m", "orchestrator.cli", "run", str(scen), "--out", str(out),
         "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
    )
    deadline = time.time() + 60
    while not out.exists() and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    assert "marked incomplete" in err.decode()
    meta = read_meta(out)
    assert meta["complete"] is False and "KeyboardInterrupt" in meta["stop_reason"]
    from orchestrator.results import load_results

    df = load_results(out)
    assert 0 < df.index[-1] < 3000.0 and df.index[-1] == pytest.approx(meta["end_time"])
