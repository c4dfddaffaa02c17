"""Morison drag of a device's drag members, relative to the undisturbed incident waves.

Each ``[[bodies.drag]]`` member of the device file is one strip of today's Morison model
(``hydro_fmu.timedomain.morison``, whose code computes the force): at its rest point p on body b
it resists the water's velocity relative to it, s = d . (v_wave(p, t) - v_p), along each of its
directions d,

    plane      F = 1/2 rho Cd A s |s| d                  (per direction, alone)
    cylinder   F = 1/2 rho Cd A |s_perp| s_perp          (its two directions normal to the axis)

with v_p the point's rigid velocity from the device's joint tree (rest geometry) and v_wave the
linear deep-water particle velocity of the wave components (those of the excitation); with an
inertia coefficient Ca, members with a ``volume`` V add rho Ca V d . a_wave (today's
``drag_ca``).
"""

from __future__ import annotations

import numpy as np

from hydro_fmu.timedomain.morison import DragStrips, StripDrag, strip_jacobian_of


def device_strips(device, rho: float) -> DragStrips | None:
    """The drag members of ``device`` as morison strips (cylinder pairs first, then the plane
    entries, each in body order, as today's platform orders them); None without members."""
    pairs: list = []
    plane: list = []
    for i, body in enumerate(device.bodies):
        for m in body.drag:
            c = 0.5 * rho * m.cd * m.area
            rows = pairs if m.type == "cylinder" else plane
            rows.extend((i, m.point, d, c, m.member, m.volume) for d in m.directions)
    rows = pairs + plane
    if not rows:
        return None
    return DragStrips(
        body=np.array([r[0] for r in rows], dtype=np.int64),
        point=np.array([r[1] for r in rows], dtype=float),
        direction=np.array([r[2] for r in rows], dtype=float),
        coeff=np.array([r[3] for r in rows], dtype=float),
        volume=np.array([r[5] for r in rows], dtype=float),
        member=[r[4] for r in rows],
        n_pairs=len(pairs) // 2,
    )


def device_drag(model, ca: float = 0.0) -> StripDrag | None:
    """The Morison drag of a ``DeviceModel``'s members on its generalized coordinates; ``ca``
    the inertia correction rho Ca V d . a_wave of members with a ``volume`` (today's
    ``drag_ca``)."""
    strips = device_strips(model.device, model.db.rho)
    if strips is None:
        return None
    G = strip_jacobian_of(strips, model.kin.reference_points, model.kin.body_map())
    return StripDrag(strips, G, model.db.rho, ca)
