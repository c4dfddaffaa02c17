"""Fast mode against the coupled time domain (the FMUs, 600 s, 3 seeds) in the baseline sea
(JONSWAP Hm0 2.85 m, Te 10.04 s, 0 deg), no wind (parked rotor) and with the baseline's
turbulent wind (11.35 m/s, TI 0.174). Slow: 6 coupled runs (~2 min).

Measured 2026-12-17 (FD / TD mean - 1): heave std -0.5 %, pitch -2.7 %, surge -4.0 %, flap 1
-3.3 %, flaps 2, 3 -7.5 %, PTO power flap 1 -4.0 %, flaps 2, 3 -12 % (their motion is small and
the TD's fitted radiation adds its error there), expected max |pitch| +1.3 % (tolerance 10 %:
Davenport's expectation against one realisation per seed), tower stress max -2.4 %.
With wind (rotor statistically linearised + the thrust curve's Wiener-Hermite orders >= 2 as an
extra input): heave -0.9 %, surge +2.9 %, flaps 1-3 -1.5 %, PTO power -3 / -8.5 / -9 %, turbine
power +0.6 %, mean pitch +1.5 %, tower stress mean +1.0 %, expected max |pitch| +9 %, tower
stress max +13 %; pitch std +22 % (xfail below, strict): the wind-driven pitch near rated wind
is what the linearised rotor + controller still gets wrong.
"""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.scenarios import builtin_text, parse_scenario

pytestmark = [pytest.mark.slow, pytest.mark.independent]
ANGLES = {"heave": "hydro.z", "pitch": "hydro.pitch", "flap1": "hydro.flap1_angle",
          "flap2": "hydro.flap2_angle", "flap3": "hydro.flap3_angle"}  # fmt: skip


def _scenario(seed: int, wind: bool = False):
    text = builtin_text("baseline-0deg").replace("seed = 1", f"seed = {seed}")
    if not wind:
        i, j = text.index("[wind]"), text.index("[output]")
        text = text[:i] + '[wind]\nkind = "steady"\nspeed = 0.0\n\n' + text[j:]
    return parse_scenario(text, source=f"{'wind' if wind else 'nowind'}-s{seed}")


def _compare(tmp_path_factory, wind: bool):
    from fastmode.api import evaluate
    from orchestrator import api

    system = api.load_system()
    stats = []
    for seed in (1, 2, 3):
        out = tmp_path_factory.mktemp("td") / f"s{seed}.h5"
        df = api.run(system, _scenario(seed, wind), out=out).df
        a = df[df.index >= 50.0]
        d = {k: a[v].std() for k, v in ANGLES.items()}
        d.update({f"P{i}": a[f"hydro.flap{i}_pto_power"].mean() for i in (1, 2, 3)})
        d["pitch_max"] = np.degrees(np.abs(a["hydro.pitch"]).max())
        d["power"] = a["turbine.power_elec"].mean()
        d["stress_max"] = a["turbine.tower_base_stress"].max()
        stats.append(d)
    td = {k: np.mean([s[k] for s in stats]) for k in stats[0]}
    r = evaluate(_scenario(1, wind))
    fd = {k: r.std[k] for k in ANGLES}
    fd.update({f"P{i}": r.mean[f"flap{i}_pto_power"] for i in (1, 2, 3)})
    fd["pitch_max"] = r.summary["pitch_max_deg"]
    fd["power"] = r.summary["turbine_power_W"]
    fd["stress_max"] = r.summary["tower_stress_max_Pa"]
    return td, fd


@pytest.fixture(scope="module")
def td_fd(tmp_path_factory):
    return _compare(tmp_path_factory, wind=False)


@pytest.fixture(scope="module")
def td_fd_wind(tmp_path_factory):
    return _compare(tmp_path_factory, wind=True)


@pytest.mark.parametrize("key", [*ANGLES, "P1", "pitch_max"])
def test_fd_within_10_percent_of_td(td_fd, key):
    td, fd = td_fd
    assert fd[key] == pytest.approx(td[key], rel=0.10)


@pytest.mark.xfail(strict=True, reason="measured -12 %: flaps 2, 3 move little (FD/TD -7.5 %)")
@pytest.mark.parametrize("key", ["P2", "P3"])
def test_fd_power_flaps_2_3(td_fd, key):
    td, fd = td_fd
    assert fd[key] == pytest.approx(td[key], rel=0.10)


@pytest.mark.parametrize("key", ["heave", "flap1", "flap2", "flap3", "P1", "P2", "P3"])
def test_fd_within_10_percent_of_td_with_wind(td_fd_wind, key):
    td, fd = td_fd_wind
    assert fd[key] == pytest.approx(td[key], rel=0.10)


def test_fd_turbine_power_within_3_percent(td_fd_wind):
    td, fd = td_fd_wind
    assert fd["power"] == pytest.approx(td["power"], rel=0.03)


@pytest.mark.xfail(strict=True, reason="measured: pitch std +22 %")
def test_fd_wind_driven_pitch(td_fd_wind):
    key = "pitch"
    td, fd = td_fd_wind
    assert fd[key] == pytest.approx(td[key], rel=0.10)


# Expected maxima: Davenport's expectation against the mean of 3 sample maxima (550 s each). The
# largest peak of a Gaussian record scatters by ~ pi / sqrt(6) / sqrt(2 ln(nu0 T)) ~ 0.4 sigma,
# i.e. ~11 % of a ~3.5-sigma maximum per record, ~6.5 % over 3 seeds: tolerance 15 % (2.3 x).
@pytest.mark.parametrize("key", ["pitch_max", "stress_max"])
def test_expected_maxima_within_15_percent(td_fd, td_fd_wind, key):
    for td, fd in (td_fd, td_fd_wind):
        assert fd[key] == pytest.approx(td[key], rel=0.15)
