"""The shell wall thickness as a design variable (issue 14, item 7): the mass model against hand
computations, the paper's statement (CG above CB) from 3 cm, the stable range against it."""

from __future__ import annotations

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hydro_fmu.design import stability as st
from hydro_fmu.design.geometry import build_geometry
from hydro_fmu.design.mass import allocate
from hydro_fmu.design.platform import DEFAULT_WALL, baseline, design_from_dict


def _flap_by_hand(d, m_flap: float) -> tuple[float, float, float]:
    """A flap is a hollow box l x w x h (wall t) with its ballast a level box on its inside
    floor: (shell mass, ballast fill level z, cog z), all closed form."""
    t, lf, wf, hf, zh = d.wall_flap, d.l_f, d.w_f, d.h_f, d.z_hinge
    inner = (lf - 2 * t) * (wf - 2 * t)
    m_shell = d.rho_steel * (lf * wf * hf - inner * (hf - 2 * t))
    m_ballast = m_flap - m_shell
    h_b = m_ballast / (d.ballast_density(d.ballast_flaps) * inner)
    z_g = (m_shell * (zh + hf / 2) + m_ballast * (zh + t + h_b / 2)) / m_flap
    return m_shell, zh + t + h_b, z_g


@pytest.mark.independent
@pytest.mark.parametrize("t", [0.01, 0.03, 0.06, 0.08])
def test_hollow_flap_mass_and_cog_by_hand(t):
    d = baseline().with_walls(t)
    mp = allocate(d)
    m_shell, level, z_g = _flap_by_hand(d, mp.mass[1])
    assert mp.shell_mass[1] == pytest.approx(m_shell, rel=1e-9)
    assert mp.fill_level[1] == pytest.approx(level, abs=1e-7)
    assert mp.cog[1, 2] == pytest.approx(z_g, abs=1e-7)


def _prisms(prisms, clip: float = np.inf) -> tuple[float, float]:
    """(volume, z first moment) of vertical prisms cut at z = clip: shoelace plan area x height,
    centroid at mid-height."""
    v = mz = 0.0
    for p in prisms:
        x, y = p.polygon[:, 0], p.polygon[:, 1]
        area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        z1 = min(p.z1, clip)
        if z1 > p.z0:
            v += area * (z1 - p.z0)
            mz += area * (z1 - p.z0) * (p.z0 + z1) / 2
    return v, mz


def _fill(prisms, volume: float) -> tuple[float, float]:
    """(level, z first moment) of ``volume`` filling the prisms' union from the bottom."""
    layers = sorted({p.z0 for p in prisms} | {p.z1 for p in prisms})
    mz, left = 0.0, volume
    for z0, z1 in zip(layers[:-1], layers[1:], strict=True):
        area = sum(_prisms([p], z1)[0] - _prisms([p], z0)[0] for p in prisms) / (z1 - z0)
        h = min(left / area, z1 - z0)
        mz += area * h * (z0 + h / 2)
        left -= area * h
        if left <= 1e-12 * volume:
            return z0 + h, mz
    raise AssertionError("ballast does not fit")


def _cg_above_cb_by_hand(d, mp) -> float:
    """z_G - z_B of the system from plan areas and heights (not the mass model's integrals):
    the platform shell (outer minus inner prisms) and its slurry filling the inside from the
    bottom, the flaps as hollow boxes, the tower (mass and cog of its closed form, test_mass),
    the RNA a point 87.6 m up; z_B from the submerged prisms."""
    geo = build_geometry(d)
    v_out, mz_out = _prisms(geo.bodies[0])
    v_in, mz_in = _prisms(geo.insides[0])
    m_shell = d.rho_steel * (v_out - v_in)
    assert m_shell == pytest.approx(mp.shell_mass[0], rel=1e-9)
    m_plat = mp.mass[0] - mp.tower_mass - mp.rna_mass
    rho_b = d.ballast_density(d.ballast_platform)
    _, mz_ballast = _fill(geo.insides[0], (m_plat - m_shell) / rho_b)
    moment = d.rho_steel * (mz_out - mz_in) + rho_b * mz_ballast
    moment += mp.tower_mass * mp.tower_cog_z + mp.rna_mass * (d.tower_top_z + d.rna_offset_z)
    moment += 3 * mp.mass[1] * _flap_by_hand(d, mp.mass[1])[2]
    z_g = moment / mp.total_mass
    v_b, mz_b = _prisms([p for body in geo.bodies for p in body], clip=0.0)
    assert v_b == pytest.approx(mp.displaced_volume, rel=1e-9)
    return z_g - mz_b / v_b


@pytest.mark.independent
def test_cg_above_cb_from_3_cm_walls_as_the_paper_states():
    """The paper: "the COG of the assembled system lies above the COB". Ours: -0.397 m at the
    former 2 cm walls (the issue's 0.48 m below was before the OC4 tower), +0.119 m at the
    default 3 cm, +1.705 m at 6 cm, by hand and by the mass model; the crossing at 2.77 cm."""
    d = baseline()
    assert (d.wall_platform, d.wall_flap) == (DEFAULT_WALL, DEFAULT_WALL) == (0.03, 0.03)
    for wall, expected in ((0.02, -0.397), (0.03, 0.119), (0.06, 1.705)):
        dw = baseline().with_walls(wall)
        mp = allocate(dw)
        hand = _cg_above_cb_by_hand(dw, mp)
        assert mp.cg_above_cb == pytest.approx(hand, abs=1e-6)
        assert hand == pytest.approx(expected, abs=0.005)
    # the CG crosses the CB at 2.77 cm: 3 cm is the smallest round plate with the CG above
    assert st.cg_equals_cb_wall(d) == pytest.approx(0.02770, abs=2e-5)


@pytest.mark.independent
def test_stable_range_against_the_wall_thickness(tmp_path):
    """The outer geometry stays, so upright GM falls by exactly the rise of z_G; the stable flap
    range of study (a) does not grow with the wall, and at 6 cm it is the paper's +-40 deg (within
    2 deg; on the 2.5 deg grid: 40.0). Measured: 47.5, 42.5, 40, 35 deg at 2, 4, 6, 8 cm."""
    walls = (0.02, 0.04, 0.06, 0.08)
    s = st.wall_thickness_sensitivity(baseline(), tmp_path, thicknesses_m=walls, n=200)
    tab = {k: np.array(v) for k, v in s["table"].items()}
    np.testing.assert_allclose(
        np.diff(tab["gm_long_upright_m"]), -np.diff(tab["cg_above_cb_m"]), atol=1e-4
    )
    assert np.all(np.diff(tab["cg_above_cb_m"]) > 0)
    assert np.all(np.diff(tab["stable_flap_range_deg"]) <= 0)
    assert np.all(np.diff(tab["min_gm_random_flaps_m"]) < 0)
    r6 = tab["stable_flap_range_deg"][walls.index(0.06)]
    assert abs(r6 - st.PAPER["slurry_stable_flap_range_deg"]) <= 2.0
    assert s["walls_giving_paper_range_m"] == [0.06]
    assert list(tab["stable_flap_range_deg"]) == [47.5, 42.5, 40.0, 35.0]  # regression
    for f in ("study_walls.csv", "study_walls.png", "study_walls_summary.json"):
        assert (tmp_path / f).stat().st_size > 0


@pytest.mark.regression
@pytest.mark.parametrize(
    ("walls", "field", "words"),
    [
        ({"platform": 0.0}, "walls.platform", "> 0"),
        ({"flap": -0.01}, "walls.flap", "> 0"),
        ({"platform": 0.5}, "walls.platform", "leaves no inside"),
        ({"flap": "thick"}, "walls.flap", "must be a number"),
    ],
)
def test_bad_walls_name_the_input(walls, field, words):
    with pytest.raises(HexsimInputError) as e:
        design_from_dict({"walls": walls})
    assert e.value.field == field and words in str(e.value)


@pytest.mark.regression
@pytest.mark.parametrize(("name", "t"), [("wall_flap", 0.2), ("wall_platform", 0.4)])
def test_shell_heavier_than_the_body_names_the_wall(name, t):
    with pytest.raises(HexsimInputError) as e:
        allocate(baseline().replace(**{name: t}))
    assert e.value.field == ("walls.flap" if name == "wall_flap" else "walls.platform")
    assert "heavier than the mass allotted" in str(e.value)
