"""Fast mode: the coupled platform + flaps + mooring + turbine linearised about its mean operating
point and solved per frequency (``hexsim fd``), for screening, co-design and fatigue.

The same design, hydro database, PTO rules, mooring and turbine definitions as the FMUs, written
separately from the time-domain path (no Cummins integrator, no radiation state-space fit): the
independent reference of the time-domain checks. Entry point: :func:`fastmode.api.evaluate`.
"""
