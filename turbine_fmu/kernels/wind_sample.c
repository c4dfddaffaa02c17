/* The turbine FMU's compiled wind sampler: the wind field between two frames at n points.
 *
 * The same arithmetic, operation by operation and in the same order, as the plain-Python
 * turbine_fmu.wind.WindField.sample_points: clamped bilinear interpolation in (y, z) on each
 * frame, then linear in time. IEEE double arithmetic without contraction (built with
 * -ffp-contract=off; SSE2 on x86-64), so the numbers are the same to the bit. No library calls.
 *
 * grid: y0, dy, z0, dz, nz (points per column), ny - 1, nz - 1 (the last cell's index + 1).
 * pts: y[0..n-1] then z[0..n-1]. Returns 0, or -1 at a NaN coordinate (the caller then runs the
 * Python sampler, which raises as before).
 */
#ifdef _WIN32
#define HX_EXPORT __declspec(dllexport)
#else
#define HX_EXPORT __attribute__((visibility("default")))
#endif

HX_EXPORT int hx_sample_points(const double *fa, const double *fb, double w, const double *grid,
                               const double *pts, long n, double *out) {
    const double y0 = grid[0], dy = grid[1], z0 = grid[2], dz = grid[3];
    const long nzs = (long)grid[4], ny = (long)grid[5], nz = (long)grid[6];
    const double fny = (double)ny, fnz = (double)nz;
    for (long k = 0; k < n; k++) {
        double gy = (pts[k] - y0) / dy;
        double gz = (pts[n + k] - z0) / dz;
        if (gy != gy || gz != gz) return -1;
        if (gy < 0.0) gy = 0.0;
        else if (gy > fny) gy = fny;
        if (gz < 0.0) gz = 0.0;
        else if (gz > fnz) gz = fnz;
        long iy = (long)gy; /* truncation, as Python's int() of a float >= 0 */
        if (iy > ny - 1) iy = ny - 1;
        long iz = (long)gz;
        if (iz > nz - 1) iz = nz - 1;
        const double fy = gy - (double)iy, fz = gz - (double)iz;
        const double ey = 1.0 - fy, ez = 1.0 - fz;
        const long i00 = iy * nzs + iz, i01 = i00 + 1, i10 = i00 + nzs, i11 = i10 + 1;
        const double a = (fa[i00] * ez + fa[i01] * fz) * ey + (fa[i10] * ez + fa[i11] * fz) * fy;
        const double b = (fb[i00] * ez + fb[i01] * fz) * ey + (fb[i10] * ez + fb[i11] * fz) * fy;
        out[k] = a + (b - a) * w;
    }
    return 0;
}
