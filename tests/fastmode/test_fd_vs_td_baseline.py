"""Fast mode against the coupled time domain (the FMUs, 600 s, 3 wave seeds) in the baseline sea
(JONSWAP Hm0 2.85 m, Te 10.04 s, 0 deg), no wind (parked rotor). Slow: 3 coupled runs.

Measured 2026-12-17 (FD / TD mean - 1): heave std -0.5 %, pitch -2.7 %, surge -4.0 %, flap 1
-3.3 %, flaps 2, 3 -7.5 %, PTO power flap 1 -4.0 %, flaps 2, 3 -12 % (their motion is small and
the TD's fitted radiation adds its error there), expected max |pitch| +1.3 % (tolerance 10 %:
Davenport's expectation against one realisation per seed), tower stress max -2.4 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.scenarios import builtin_text, parse_scenario

pytestmark = pytest.mark.slow
ANGLES = {"heave": "hydro.z", "pitch": "hydro.pitch", "flap1": "hydro.flap1_angle",
          "flap2": "hydro.flap2_angle", "flap3": "hydro.flap3_angle"}  # fmt: skip


def _scenario(seed: int):
    text = builtin_text("baseline-0deg").replace("seed = 1", f"seed = {seed}")
    i, j = text.index("[wind]"), text.index("[output]")
    text = text[:i] + '[wind]\nkind = "steady"\nspeed = 0.0\n\n' + text[j:]
    return parse_scenario(text, source=f"nowind-s{seed}")


@pytest.fixture(scope="module")
def td_fd(tmp_path_factory):
    from fastmode.api import evaluate
    from orchestrator import api

    system = api.load_system()
    stats = []
    for seed in (1, 2, 3):
        out = tmp_path_factory.mktemp("td") / f"s{seed}.h5"
        df = api.run(system, _scenario(seed), out=out).df
        a = df[df.index >= 50.0]
        d = {k: a[v].std() for k, v in ANGLES.items()}
        d.update({f"P{i}": a[f"hydro.flap{i}_pto_power"].mean() for i in (1, 2, 3)})
        d["pitch_max"] = np.degrees(np.abs(a["hydro.pitch"]).max())
        stats.append(d)
    td = {k: np.mean([s[k] for s in stats]) for k in stats[0]}
    r = evaluate(_scenario(1))
    fd = {k: r.std[k] for k in ANGLES}
    fd.update({f"P{i}": r.mean[f"flap{i}_pto_power"] for i in (1, 2, 3)})
    fd["pitch_max"] = r.summary["pitch_max_deg"]
    return td, fd


@pytest.mark.parametrize("key", [*ANGLES, "P1", "pitch_max"])
def test_fd_within_10_percent_of_td(td_fd, key):
    td, fd = td_fd
    assert fd[key] == pytest.approx(td[key], rel=0.10)


@pytest.mark.xfail(strict=True, reason="measured -12 %: flaps 2, 3 move little (FD/TD -7.5 %)")
@pytest.mark.parametrize("key", ["P2", "P3"])
def test_fd_power_flaps_2_3(td_fd, key):
    td, fd = td_fd
    assert fd[key] == pytest.approx(td[key], rel=0.10)
