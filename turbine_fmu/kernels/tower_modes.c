/* The turbine FMU's compiled tower step: the flexible tower's modes over one step.
 *
 * The same arithmetic, operation by operation and in the same order, as the plain-Python
 * turbine_fmu.tower_dynamics.TowerDynamics.step_loads for a step h > 0: each mode's forcing per
 * unit modal mass, its exact first-order-hold step, and the elastic tower-base moment. IEEE double
 * arithmetic without contraction (-ffp-contract=off), so the numbers are the same to the bit.
 *
 * consts: per direction d (0 fore-aft, 1 side-side) and mode k, 15 values at 15 (n d + k): L0, H,
 *   phi'(L), modal mass, 2 zeta w, w^2, phi(s), then the step's a, b, c, e, g, i, j, l; after
 *   them the n hub levers 1 + z_hub phi'(L) of the fore-aft modes.
 * in: fore-aft e_b, e_1, f_top, m_top, f_s, c_hub, z_hub; side-side e_b, e_1, f_top, m_top, f_s;
 *   e_z. state: q, q', forcing of the fore-aft modes, then of the side-side ones (n each),
 *   advanced in place. out: the two directions' sums (base_moments before its sign).
 */
#ifdef _WIN32
#define HX_EXPORT __declspec(dllexport)
#else
#define HX_EXPORT __attribute__((visibility("default")))
#endif

HX_EXPORT void hx_tower_step(const double *consts, long n, const double *in, double *state,
                             double *out) {
    const double *lever = consts + 30 * n;
    const double e_z = in[12];
    for (int d = 0; d < 2; d++) {
        const double *x = d == 0 ? in : in + 7;
        const double e_b = x[0], e_1 = x[1], f_top = x[2], f_s = x[4];
        double m_top = x[3], f_all = f_top;
        double *q = state + 3 * n * d, *v = q + n, *f = v + n;
        if (d == 0 && in[5] != 0.0) { /* the rotor's damping on the hub's elastic velocity */
            const double c_hub = in[5], z_hub = in[6];
            double damp = 0.0;
            for (long k = 0; k < n; k++) damp += v[k] * lever[k];
            f_all -= c_hub * damp;
            m_top = m_top + z_hub * (f_all - f_top);
        }
        double m = 0.0;
        for (long k = 0; k < n; k++) {
            const double *c = consts + 15 * (n * d + k);
            const double l0 = c[0], hk = c[1], sl = c[2], mk = c[3], c2 = c[4], w2 = c[5];
            const double fk = (-(l0 * e_b + hk * e_1) + f_all + sl * m_top + c[6] * f_s) / mk;
            const double q1 = c[7] * q[k] + c[8] * v[k] + c[9] * f[k] + c[10] * fk;
            const double v1 = c[11] * q[k] + c[12] * v[k] + c[13] * f[k] + c[14] * fk;
            m += hk * (fk - c2 * v1 - w2 * q1) - e_z * l0 * q1;
            q[k] = q1;
            v[k] = v1;
            f[k] = fk;
        }
        out[d] = m;
    }
}
