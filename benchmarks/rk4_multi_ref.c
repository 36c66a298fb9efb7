/* Scalar C reference of ridelab.kernel_multi.rk4_multi for one lane: the same arithmetic in
 * the same order (force-form RK4 of a lumped model -- benchmarks/multi.py runs the pitch
 * plane -- ramp-form dampers, unilateral-tyre cap, optional stops, DF2T Wk filter per seat,
 * accumulators).  Compiled on the fly by benchmarks/multi.py (gcc -O2, x86-64 baseline: no
 * FMA); reads the lane's inputs from a binary file, prints the best time of `reps` runs, the
 * recorded steps, the accumulators and the final state (%.17g) for comparison.
 * Not part of the package. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

enum { ST_IMU, ST_KS, ST_KT, ST_CT, ST_X, ST_Y, ST_W, ST_IW, ST_CAP, ST_CB, ST_CR, ST_KSTOP,
       ST_CSTOP, N_ST };
enum { SE_IMD, SE_KD, SE_CD, SE_X, SE_Y, N_SE };
enum { AS_AW2, AS_AD2, AS_AS2, AS_AW4, AS_AWMAX, AS_ADMAX, AS_ASMAX, N_AS };
enum { AT_SDD2, AT_SDDMAX, AT_SDDMIN, AT_SDDSUM, AT_TDL2, AT_TDLMAX, AT_TYMIN, AT_OFF, N_AT };

typedef struct {
    int nst, nb, nse, R, stops;
    const double *pst, *s0, *off, *rb, *rd, *pb, *pse;
} Model;

static void deriv(const Model *M, const double *q, const double *v, const double *yy,
                  const double *yv, double *a, double *ft_o, double *d_o)
{
    int nst = M->nst, nb = M->nb, nse = M->nse, R = M->R;
    double z = q[nst], vz = v[nst], th = 0.0, vth = 0.0, ph = 0.0, vph = 0.0;
    if (nb > 1) { th = q[nst + 1]; vth = v[nst + 1]; }
    if (nb > 2) { ph = q[nst + 2]; vph = v[nst + 2]; }
    double fz = 0.0, my = 0.0, mx = 0.0;
    int o = nst + nb;
    for (int s = 0; s < nse; s++) {
        const double *p = M->pse + N_SE * s;
        double zb = z, vzb = vz;
        if (nb > 1) { zb = zb + p[SE_X] * th; vzb = vzb + p[SE_X] * vth; }
        if (nb > 2) { zb = zb + p[SE_Y] * ph; vzb = vzb + p[SE_Y] * vph; }
        double fs = p[SE_KD] * (q[o + s] - zb) + p[SE_CD] * (v[o + s] - vzb);
        a[o + s] = -fs * p[SE_IMD];
        fz = fz + fs;
        if (nb > 1) my = my + p[SE_X] * fs;
        if (nb > 2) mx = mx + p[SE_Y] * fs;
    }
    for (int i = 0; i < nst; i++) {
        const double *p = M->pst + N_ST * i;
        double zb = z, vzb = vz;
        if (nb > 1) { zb = zb + p[ST_X] * th; vzb = vzb + p[ST_X] * vth; }
        if (nb > 2) { zb = zb + p[ST_Y] * ph; vzb = vzb + p[ST_Y] * vph; }
        double xu = q[i], vu = v[i];
        double d = zb - xu, vr = vzb - vu;
        double fd = M->s0[i] * vr + M->off[i];
        for (int r = 0; r < R; r++) {
            double qq = vr - M->rb[i * R + r];
            if (qq > 0.0) fd += M->rd[i * R + r] * qq;
        }
        double fsp = p[ST_KS] * d;
        double ft = p[ST_KT] * (xu - yy[i]) + p[ST_CT] * (vu - yv[i]);
        if (ft > p[ST_CAP]) ft = p[ST_CAP];
        double sp = fsp + fd;
        fz = fz - fsp - fd;
        if (M->stops) {
            double k = p[ST_KSTOP], c = p[ST_CSTOP], fb = 0.0, fr = 0.0;
            double qb = -d - p[ST_CB];
            if (qb > 0.0) { fb = k * qb - c * vr; if (fb < 0.0) fb = 0.0; }
            double qr = d - p[ST_CR];
            if (qr > 0.0) { fr = k * qr + c * vr; if (fr < 0.0) fr = 0.0; }
            double fstop = fr - fb;
            sp = sp + fstop;
            fz = fz - fstop;
        }
        a[i] = (sp - ft) * p[ST_IMU];
        if (nb > 1) my = my - p[ST_X] * sp;
        if (nb > 2) mx = mx - p[ST_Y] * sp;
        ft_o[i] = ft;
        d_o[i] = d;
    }
    a[nst] = fz * M->pb[0];
    if (nb > 1) a[nst + 1] = my * M->pb[1];
    if (nb > 2) a[nst + 2] = mx * M->pb[2];
}

#define NMAX 64
static long lane(const Model *M, double h, long nri, long nsteps, long count, const double *y,
                 const double *yd, int S, const double *sos, double *u, double *zf, double *acc_se,
                 double *acc_st, int *fail)
{
    int nst = M->nst, nb = M->nb, nse = M->nse, n = nst + nb + nse;
    double half = 0.5 * h, sixth = h / 6.0;
    double q[NMAX], v[NMAX], q2[NMAX], v2[NMAX], q3[NMAX], v3[NMAX], q4[NMAX], v4[NMAX];
    double a1[NMAX], a2[NMAX], a3[NMAX], a4[NMAX], ft[NMAX], dd[NMAX], yy[NMAX], yv[NMAX];
    for (int k = 0; k < n; k++) { q[k] = u[k]; v[k] = u[n + k]; }
    for (int i = 0; i < nse * N_AS; i++) acc_se[i] = 0.0;
    for (int i = 0; i < nst * N_AT; i++) acc_st[i] = (i % N_AT == AT_TYMIN) ? INFINITY : 0.0;
    long k_done = 0;
    *fail = 0;
    for (long k = 0; k < nsteps; k++) {
        long j = 2 * k;
        for (int i = 0; i < nst; i++) { yy[i] = y[i * count + j]; yv[i] = yd[i * count + j]; }
        deriv(M, q, v, yy, yv, a1, ft, dd);
        int rec = k >= nri;
        for (int s = 0; s < nse; s++) {
            double x = a1[nst + nb + s], ad = x;
            double *z = zf + 2 * S * s;
            for (int m = 0; m < S; m++) {
                const double *c = sos + 6 * m;
                double yo = c[0] * x + z[2 * m];
                z[2 * m] = c[1] * x - c[4] * yo + z[2 * m + 1];
                z[2 * m + 1] = c[2] * x - c[5] * yo;
                x = yo;
            }
            if (rec) {
                const double *p = M->pse + N_SE * s;
                double *A = acc_se + N_AS * s;
                double as = a1[nst];
                if (nb > 1) as = as + p[SE_X] * a1[nst + 1];
                if (nb > 2) as = as + p[SE_Y] * a1[nst + 2];
                A[AS_AW2] += x * x; A[AS_AW4] += (x * x) * (x * x); A[AS_AD2] += ad * ad;
                A[AS_AS2] += as * as;
                if (fabs(x) > A[AS_AWMAX]) A[AS_AWMAX] = fabs(x);
                if (fabs(ad) > A[AS_ADMAX]) A[AS_ADMAX] = fabs(ad);
                if (fabs(as) > A[AS_ASMAX]) A[AS_ASMAX] = fabs(as);
            }
        }
        if (rec) {
            for (int i = 0; i < nst; i++) {
                const double *p = M->pst + N_ST * i;
                double *A = acc_st + N_AT * i;
                double d = dd[i], tl = ft[i] * p[ST_IW], load = p[ST_W] - ft[i];
                A[AT_SDD2] += d * d; A[AT_SDDSUM] += d; A[AT_TDL2] += tl * tl;
                if (-d > A[AT_SDDMAX]) A[AT_SDDMAX] = -d;
                if (-d < A[AT_SDDMIN]) A[AT_SDDMIN] = -d;
                if (fabs(tl) > A[AT_TDLMAX]) A[AT_TDLMAX] = fabs(tl);
                if (load < A[AT_TYMIN]) A[AT_TYMIN] = load;
                if (ft[i] >= p[ST_W]) A[AT_OFF] += 1.0;
            }
        }
        for (int i = 0; i < nst; i++) { yy[i] = y[i * count + j + 1]; yv[i] = yd[i * count + j + 1]; }
        for (int m = 0; m < n; m++) { q2[m] = q[m] + half * v[m]; v2[m] = v[m] + half * a1[m]; }
        deriv(M, q2, v2, yy, yv, a2, ft, dd);
        for (int m = 0; m < n; m++) { q3[m] = q[m] + half * v2[m]; v3[m] = v[m] + half * a2[m]; }
        deriv(M, q3, v3, yy, yv, a3, ft, dd);
        for (int i = 0; i < nst; i++) { yy[i] = y[i * count + j + 2]; yv[i] = yd[i * count + j + 2]; }
        for (int m = 0; m < n; m++) { q4[m] = q[m] + h * v3[m]; v4[m] = v[m] + h * a3[m]; }
        deriv(M, q4, v4, yy, yv, a4, ft, dd);
        for (int m = 0; m < n; m++) q[m] += sixth * (v[m] + 2.0 * (v2[m] + v3[m]) + v4[m]);
        for (int m = 0; m < n; m++) v[m] += sixth * (a1[m] + 2.0 * (a2[m] + a3[m]) + a4[m]);
        k_done = k + 1;
        if ((k & 1023) == 1023) {
            int bad = 0;
            for (int m = 0; m < n; m++) if (!(fabs(q[m]) < 1e3)) bad = 1;
            if (bad) { *fail = 1; break; }
        }
    }
    for (int m = 0; m < n; m++) { u[m] = q[m]; u[n + m] = v[m]; }
    return k_done > nri ? k_done - nri : 0;
}

static double *rd_doubles(FILE *f, long n)
{
    double *a = malloc(sizeof(double) * (n > 0 ? n : 1));
    if (fread(a, sizeof(double), n, f) != (size_t)n) { fprintf(stderr, "short read\n"); exit(1); }
    return a;
}

int main(int argc, char **argv)
{
    /* file: h nri nsteps nst nb nse R S count stops (doubles), pst[nst*13], s0[nst], off[nst],
       rb[nst*R], rd[nst*R], pb[3], pse[nse*5], sos[6S], u[2n], z[nse*2S], y[nst*count],
       yd[nst*count] */
    if (argc < 3) { fprintf(stderr, "usage: rk4_multi_ref FILE REPS\n"); return 2; }
    FILE *f = fopen(argv[1], "rb");
    if (!f) { perror(argv[1]); return 1; }
    int reps = atoi(argv[2]);
    double *hd = rd_doubles(f, 10);
    double h = hd[0];
    long nri = (long)hd[1], ns = (long)hd[2], count = (long)hd[8];
    Model M;
    M.nst = (int)hd[3]; M.nb = (int)hd[4]; M.nse = (int)hd[5]; M.R = (int)hd[6];
    int S = (int)hd[7];
    M.stops = (int)hd[9];
    int n = M.nst + M.nb + M.nse;
    if (n > NMAX) { fprintf(stderr, "too many dofs\n"); return 2; }
    M.pst = rd_doubles(f, M.nst * N_ST); M.s0 = rd_doubles(f, M.nst); M.off = rd_doubles(f, M.nst);
    M.rb = rd_doubles(f, M.nst * M.R); M.rd = rd_doubles(f, M.nst * M.R);
    M.pb = rd_doubles(f, 3); M.pse = rd_doubles(f, M.nse * N_SE);
    double *sos = rd_doubles(f, 6 * S), *u0 = rd_doubles(f, 2 * n), *z0 = rd_doubles(f, M.nse * 2 * S);
    double *y = rd_doubles(f, M.nst * count), *yd = rd_doubles(f, M.nst * count);
    fclose(f);
    double *u = malloc(sizeof(double) * 2 * n), *zf = malloc(sizeof(double) * (M.nse * 2 * S + 1));
    double *acc_se = malloc(sizeof(double) * (M.nse * N_AS + 1)), *acc_st = malloc(sizeof(double) * M.nst * N_AT);
    double best = 1e300;
    long steps = 0;
    int fail = 0;
    for (int r = 0; r < reps; r++) {
        for (int i = 0; i < 2 * n; i++) u[i] = u0[i];
        for (int i = 0; i < M.nse * 2 * S; i++) zf[i] = z0[i];
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        steps = lane(&M, h, nri, ns, count, y, yd, S, sos, u, zf, acc_se, acc_st, &fail);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
        if (dt < best) best = dt;
    }
    printf("%.9g %ld %d\n", best, ns, fail);
    for (int i = 0; i < M.nse * N_AS; i++) printf("%.17g\n", acc_se[i]);
    for (int i = 0; i < M.nst * N_AT; i++) printf("%.17g\n", acc_st[i]);
    for (int i = 0; i < 2 * n; i++) printf("%.17g\n", u[i]);
    return 0;
}
