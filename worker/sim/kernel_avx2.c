/* SPDX-License-Identifier: GPL-3.0-or-later */
/* kernel_avx2.c - the force kernel's springs and pressure four at a time
 * (AVX2), for the CPUs that have it; sim_kernel.inl's scalar loops are
 * the path for every other machine and the definition of the result.
 *
 * Same bits as the scalar loops, by construction: each lane performs the
 * scalar code's IEEE operations (+, -, *, /, sqrt: all correctly rounded,
 * so a lane and a scalar give the same double) in the same order, with no
 * fused multiply-add (the functions are compiled for "avx2" only, which
 * does not include FMA, and the build has -ffp-contract=off); the forces
 * are then added to each node in the scalar code's order, spring by
 * spring and triangle by triangle, one (fx, fy) pair per node at a time
 * (the two lanes of a pair are the scalar code's two separate sums).
 * test_sim_simd_kernel_bit_identical checks both paths on random bodies,
 * degenerate springs and counts that leave a remainder.
 *
 * Layout: each node's state, force and actuation are copied into a record
 * of its own (w->kr, one 64-byte cache line per node: x, y, vx, vy, fx,
 * fy, act), so one 256-bit load brings a spring's end, one 128-bit add
 * takes its force there, and one shift of the node index addresses both;
 * fx, fy are written from the records at the end. */
#include "sim_internal.h"

#if SIM_HAVE_AVX2

#include <cpuid.h>
#include <math.h>
#include <immintrin.h>

#include "sim_kernel.inl" /* ground_contact, for the last nodes */

#define AVX2 __attribute__((target("avx2")))

int sim_cpu_has_avx2(void)
{
    /* cpuid leaf 7 bit 5 (AVX2) and the OS saving the ymm registers
       (leaf 1: OSXSAVE, AVX; XCR0 bits 1-2) */
    unsigned a, b, c, d;
    if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & bit_OSXSAVE) || !(c & bit_AVX))
        return 0;
    unsigned lo, hi;
    __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    if ((lo & 6u) != 6u)
        return 0;
    if (__get_cpuid_max(0, NULL) < 7)
        return 0;
    __cpuid_count(7, 0, a, b, c, d);
    return (b & bit_AVX2) != 0;
}

/* One node's record in w->kr: 8 doubles, 64-byte aligned (a cache line). */
enum { R_X = 0, R_Y = 1, R_U = 2, R_V = 3, R_FX = 4, R_FY = 5, R_ACT = 6, R_SIZE = 8 };

/* Node i's record; indices were checked by the setters (0 <= i < n), so
 * the unsigned widening is one move and the offset one shift. */
#define REC(r, i) ((r) + (size_t)(uint32_t)(i) * R_SIZE)

/* How the force starts (forces() in sim_kernel.inl): (0, 0); (0, -m g),
 * the scalar code's negated mass times g; or (-m gx, -m gy), tilted on a
 * slope or lightened in the shore (sim_gravity_vector). The first two
 * write x = +0, the third -m times gx (which is -0 for gx = 0): kept
 * apart, as the scalar code keeps them. */
enum { START_ZERO, START_DOWN, START_VECTOR };

/* Records from the state: (x, y, vx, vy), the force's start, and act. */
AVX2 static void pack(const SimWorld *w, int start, double gx, double gy, const double *px, const double *py,
                      const double *vx, const double *vy, double *r)
{
    const int n = w->n_nodes;
    const double *act = w->act;
    const __m256d vgx = _mm256_set1_pd(gx), vgy = _mm256_set1_pd(gy), sign = _mm256_set1_pd(-0.0);
    const __m256d zero = _mm256_setzero_pd();
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d x = _mm256_loadu_pd(px + i), y = _mm256_loadu_pd(py + i);
        __m256d u = _mm256_loadu_pd(vx + i), v = _mm256_loadu_pd(vy + i);
        __m256d mm = _mm256_xor_pd(_mm256_loadu_pd(w->mass + i), sign); /* -m */
        __m256d fx = start == START_VECTOR ? _mm256_mul_pd(mm, vgx) : zero;
        __m256d fy = start == START_ZERO ? zero : _mm256_mul_pd(mm, vgy);
        __m256d a = _mm256_loadu_pd(act + i);
        /* 4 x 4 transposes: (x, y, u, v) and (fx, fy, act, 0) of nodes i..i+3 */
        __m256d t0 = _mm256_unpacklo_pd(x, y), t1 = _mm256_unpackhi_pd(x, y); /* x0 y0 x2 y2 | x1 y1 x3 y3 */
        __m256d t2 = _mm256_unpacklo_pd(u, v), t3 = _mm256_unpackhi_pd(u, v);
        __m256d s0 = _mm256_unpacklo_pd(fx, fy), s1 = _mm256_unpackhi_pd(fx, fy);
        __m256d s2 = _mm256_unpacklo_pd(a, zero), s3 = _mm256_unpackhi_pd(a, zero);
        double *r0 = r + (size_t)i * R_SIZE;
        _mm256_store_pd(r0, _mm256_permute2f128_pd(t0, t2, 0x20));
        _mm256_store_pd(r0 + 4, _mm256_permute2f128_pd(s0, s2, 0x20));
        _mm256_store_pd(r0 + 8, _mm256_permute2f128_pd(t1, t3, 0x20));
        _mm256_store_pd(r0 + 12, _mm256_permute2f128_pd(s1, s3, 0x20));
        _mm256_store_pd(r0 + 16, _mm256_permute2f128_pd(t0, t2, 0x31));
        _mm256_store_pd(r0 + 20, _mm256_permute2f128_pd(s0, s2, 0x31));
        _mm256_store_pd(r0 + 24, _mm256_permute2f128_pd(t1, t3, 0x31));
        _mm256_store_pd(r0 + 28, _mm256_permute2f128_pd(s1, s3, 0x31));
    }
    for (; i < n; i++) {
        double *ri = r + (size_t)i * R_SIZE;
        ri[R_X] = px[i];
        ri[R_Y] = py[i];
        ri[R_U] = vx[i];
        ri[R_V] = vy[i];
        ri[R_FX] = start == START_VECTOR ? -w->mass[i] * gx : 0.0;
        ri[R_FY] = start == START_ZERO ? 0.0 : -w->mass[i] * gy;
        ri[R_ACT] = act[i];
    }
}

/* pack for a term set without gravity or actuation (the disc scene's):
 * the same (x, y, vx, vy) and the same +0 force start as pack's
 * START_ZERO, without the mass, the force's lanes and act (springs reads
 * a record's act only with actuation; the slot is left as it was). */
AVX2 static void pack_still(const SimWorld *w, const double *px, const double *py, const double *vx,
                            const double *vy, double *r)
{
    const int n = w->n_nodes;
    const __m128d zero = _mm_setzero_pd();
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d x = _mm256_loadu_pd(px + i), y = _mm256_loadu_pd(py + i);
        __m256d u = _mm256_loadu_pd(vx + i), v = _mm256_loadu_pd(vy + i);
        __m256d t0 = _mm256_unpacklo_pd(x, y), t1 = _mm256_unpackhi_pd(x, y); /* x0 y0 x2 y2 | x1 y1 x3 y3 */
        __m256d t2 = _mm256_unpacklo_pd(u, v), t3 = _mm256_unpackhi_pd(u, v);
        double *r0 = r + (size_t)i * R_SIZE;
        _mm256_store_pd(r0, _mm256_permute2f128_pd(t0, t2, 0x20));
        _mm_store_pd(r0 + R_FX, zero);
        _mm256_store_pd(r0 + 8, _mm256_permute2f128_pd(t1, t3, 0x20));
        _mm_store_pd(r0 + 8 + R_FX, zero);
        _mm256_store_pd(r0 + 16, _mm256_permute2f128_pd(t0, t2, 0x31));
        _mm_store_pd(r0 + 16 + R_FX, zero);
        _mm256_store_pd(r0 + 24, _mm256_permute2f128_pd(t1, t3, 0x31));
        _mm_store_pd(r0 + 24 + R_FX, zero);
    }
    for (; i < n; i++) {
        double *ri = r + (size_t)i * R_SIZE;
        ri[R_X] = px[i];
        ri[R_Y] = py[i];
        ri[R_U] = vx[i];
        ri[R_V] = vy[i];
        ri[R_FX] = 0.0;
        ri[R_FY] = 0.0;
    }
}

/* (fx, fy) of a record += g (a's x, a's y: separate sums, so a pair of
 * lanes is the scalar code's two additions). */
AVX2 static inline void add_f(double *ri, __m128d g)
{
    _mm_store_pd(ri + R_FX, _mm_add_pd(_mm_load_pd(ri + R_FX), g));
}

AVX2 static inline void sub_f(double *ri, __m128d g)
{
    _mm_store_pd(ri + R_FX, _mm_sub_pd(_mm_load_pd(ri + R_FX), g));
}

/* One spring, scalar: spring_forces' body on the records. */
AVX2 static inline void spring_one(const SimWorld *w, int s, int actuation, double k, double c, double *r)
{
    double *A = REC(r, w->sa[s]), *B = REC(r, w->sb[s]);
    double dx = B[R_X] - A[R_X], dy = B[R_Y] - A[R_Y];
    double len = sqrt(dx * dx + dy * dy);
    double inv = len > 0.0 ? 1.0 / len : 0.0;
    double ux = dx * inv, uy = dy * inv;
    double L = w->rest[s];
    if (actuation)
        L = L * (1.0 + A[R_ACT] + B[R_ACT]);
    double vr = (B[R_U] - A[R_U]) * ux + (B[R_V] - A[R_V]) * uy;
    double fs = k * (len - L) + c * vr;
    __m128d g = _mm_set_pd(fs * uy, fs * ux);
    add_f(A, g);
    sub_f(B, g);
}

/* spring_forces (sim_kernel.inl), four springs per iteration: the same
 * operations lane by lane, the forces added spring by spring. Inlined
 * into springs() with actuation a constant, so the loop has no test. */
AVX2 static inline __attribute__((always_inline)) void springs_with(const SimWorld *w, const int actuation,
                                                                    double k, double c, double *r)
{
    double *const *sa = w->ko_sa, *const *sb = w->ko_sb;
    const double *rest = w->rest;
    const __m256d vk = _mm256_set1_pd(k), vc = _mm256_set1_pd(c), one = _mm256_set1_pd(1.0);
    const __m256d zero = _mm256_setzero_pd();
    const int ns = w->n_springs;
    int s = 0;
    for (; s + 4 <= ns; s += 4) {
        double *A0 = sa[s], *A1 = sa[s + 1], *A2 = sa[s + 2], *A3 = sa[s + 3];
        double *B0 = sb[s], *B1 = sb[s + 1], *B2 = sb[s + 2], *B3 = sb[s + 3];
        /* (dx, dy, dvx, dvy) of each spring, then transposed */
        __m256d d0 = _mm256_sub_pd(_mm256_load_pd(B0), _mm256_load_pd(A0));
        __m256d d1 = _mm256_sub_pd(_mm256_load_pd(B1), _mm256_load_pd(A1));
        __m256d d2 = _mm256_sub_pd(_mm256_load_pd(B2), _mm256_load_pd(A2));
        __m256d d3 = _mm256_sub_pd(_mm256_load_pd(B3), _mm256_load_pd(A3));
        __m256d t0 = _mm256_unpacklo_pd(d0, d1), t1 = _mm256_unpackhi_pd(d0, d1);
        __m256d t2 = _mm256_unpacklo_pd(d2, d3), t3 = _mm256_unpackhi_pd(d2, d3);
        __m256d dx = _mm256_permute2f128_pd(t0, t2, 0x20), du = _mm256_permute2f128_pd(t0, t2, 0x31);
        __m256d dy = _mm256_permute2f128_pd(t1, t3, 0x20), dv = _mm256_permute2f128_pd(t1, t3, 0x31);
        __m256d len = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)));
        __m256d inv = _mm256_and_pd(_mm256_cmp_pd(len, zero, _CMP_GT_OQ), _mm256_div_pd(one, len));
        __m256d ux = _mm256_mul_pd(dx, inv), uy = _mm256_mul_pd(dy, inv);
        __m256d L = _mm256_loadu_pd(rest + s);
        if (actuation) {
            __m256d aa = _mm256_set_pd(A3[R_ACT], A2[R_ACT], A1[R_ACT], A0[R_ACT]);
            __m256d ab = _mm256_set_pd(B3[R_ACT], B2[R_ACT], B1[R_ACT], B0[R_ACT]);
            L = _mm256_mul_pd(L, _mm256_add_pd(_mm256_add_pd(one, aa), ab));
        }
        __m256d vr = _mm256_add_pd(_mm256_mul_pd(du, ux), _mm256_mul_pd(dv, uy));
        __m256d fs = _mm256_add_pd(_mm256_mul_pd(vk, _mm256_sub_pd(len, L)), _mm256_mul_pd(vc, vr));
        __m256d gx = _mm256_mul_pd(fs, ux), gy = _mm256_mul_pd(fs, uy);
        __m256d g02 = _mm256_unpacklo_pd(gx, gy), g13 = _mm256_unpackhi_pd(gx, gy); /* (gx, gy) of 0, 2 | 1, 3 */
        __m128d g0 = _mm256_castpd256_pd128(g02), g1 = _mm256_castpd256_pd128(g13);
        __m128d g2 = _mm256_extractf128_pd(g02, 1), g3 = _mm256_extractf128_pd(g13, 1);
        add_f(A0, g0);
        sub_f(B0, g0);
        add_f(A1, g1);
        sub_f(B1, g1);
        add_f(A2, g2);
        sub_f(B2, g2);
        add_f(A3, g3);
        sub_f(B3, g3);
    }
    for (; s < ns; s++)
        spring_one(w, s, actuation, k, c, r);
}

AVX2 static void springs(const SimWorld *w, int actuation, double k, double c, double *r)
{
    if (actuation)
        springs_with(w, 1, k, c, r);
    else
        springs_with(w, 0, k, c, r);
}

/* One triangle, scalar: area_forces' body on the records. */
AVX2 static inline void tri_one(const SimWorld *w, int t, double ka, double *r)
{
    double *A = REC(r, w->ta[t]), *B = REC(r, w->tb[t]), *C = REC(r, w->tc[t]);
    double xa = A[R_X], ya = A[R_Y], xb = B[R_X], yb = B[R_Y], xc = C[R_X], yc = C[R_Y];
    double S = 0.5 * ((xb - xa) * (yc - ya) - (xc - xa) * (yb - ya));
    double m = -0.5 * ka * (S - w->area0[t]);
    add_f(A, _mm_set_pd(m * (xc - xb), m * (yb - yc)));
    add_f(B, _mm_set_pd(m * (xa - xc), m * (yc - ya)));
    add_f(C, _mm_set_pd(m * (xb - xa), m * (ya - yb)));
}

/* (x, y) of records P0..P3 as x = (x0, x2, x1, x3), y likewise: the lane
 * order of unpacklo/hi over two (x, y, x, y) registers. */
AVX2 static inline void xy4(const double *P0, const double *P1, const double *P2, const double *P3, __m256d *x,
                            __m256d *y)
{
    __m256d lo = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(P0)), _mm_load_pd(P1), 1);
    __m256d hi = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(P2)), _mm_load_pd(P3), 1);
    *x = _mm256_unpacklo_pd(lo, hi);
    *y = _mm256_unpackhi_pd(lo, hi);
}

/* area_forces (sim_kernel.inl), four triangles per iteration. Lanes hold
 * triangles (t, t+2, t+1, t+3) (xy4's order, S0 loaded to match);
 * unpacklo/hi of (gx, gy) then give the pairs of triangles (t | t+1) and
 * (t+2 | t+3), added triangle by triangle. */
AVX2 static void areas(const SimWorld *w, double ka, double *r)
{
    double *const *ta = w->ko_ta, *const *tb = w->ko_tb, *const *tc = w->ko_tc;
    const __m256d half = _mm256_set1_pd(0.5), mka = _mm256_set1_pd(-0.5 * ka);
    const int nt = w->n_tris;
    int t = 0;
    for (; t + 4 <= nt; t += 4) {
        __m256d xa, ya, xb, yb, xc, yc;
        xy4(ta[t], ta[t + 1], ta[t + 2], ta[t + 3], &xa, &ya);
        xy4(tb[t], tb[t + 1], tb[t + 2], tb[t + 3], &xb, &yb);
        xy4(tc[t], tc[t + 1], tc[t + 2], tc[t + 3], &xc, &yc);
        __m256d S = _mm256_mul_pd(half, _mm256_sub_pd(_mm256_mul_pd(_mm256_sub_pd(xb, xa), _mm256_sub_pd(yc, ya)),
                                                      _mm256_mul_pd(_mm256_sub_pd(xc, xa), _mm256_sub_pd(yb, ya))));
        __m256d S0 = _mm256_permute4x64_pd(_mm256_loadu_pd(w->area0 + t), _MM_SHUFFLE(3, 1, 2, 0));
        __m256d m = _mm256_mul_pd(mka, _mm256_sub_pd(S, S0));
        __m256d ax = _mm256_mul_pd(m, _mm256_sub_pd(yb, yc)), ay = _mm256_mul_pd(m, _mm256_sub_pd(xc, xb));
        __m256d bx = _mm256_mul_pd(m, _mm256_sub_pd(yc, ya)), by = _mm256_mul_pd(m, _mm256_sub_pd(xa, xc));
        __m256d cx = _mm256_mul_pd(m, _mm256_sub_pd(ya, yb)), cy = _mm256_mul_pd(m, _mm256_sub_pd(xb, xa));
        __m256d a01 = _mm256_unpacklo_pd(ax, ay), a23 = _mm256_unpackhi_pd(ax, ay);
        __m256d b01 = _mm256_unpacklo_pd(bx, by), b23 = _mm256_unpackhi_pd(bx, by);
        __m256d c01 = _mm256_unpacklo_pd(cx, cy), c23 = _mm256_unpackhi_pd(cx, cy);
        add_f(ta[t], _mm256_castpd256_pd128(a01));
        add_f(tb[t], _mm256_castpd256_pd128(b01));
        add_f(tc[t], _mm256_castpd256_pd128(c01));
        add_f(ta[t + 1], _mm256_extractf128_pd(a01, 1));
        add_f(tb[t + 1], _mm256_extractf128_pd(b01, 1));
        add_f(tc[t + 1], _mm256_extractf128_pd(c01, 1));
        add_f(ta[t + 2], _mm256_castpd256_pd128(a23));
        add_f(tb[t + 2], _mm256_castpd256_pd128(b23));
        add_f(tc[t + 2], _mm256_castpd256_pd128(c23));
        add_f(ta[t + 3], _mm256_extractf128_pd(a23, 1));
        add_f(tb[t + 3], _mm256_extractf128_pd(b23, 1));
        add_f(tc[t + 3], _mm256_extractf128_pd(c23, 1));
    }
    for (; t < nt; t++)
        tri_one(w, t, ka, r);
}

/* One outline edge, scalar: drag_forces' body on the records. */
AVX2 static inline void drag_one(const SimWorld *w, int e, double cn, double ct, double *r)
{
    double *A = REC(r, w->ea[e]), *B = REC(r, w->eb[e]);
    double ex = B[R_X] - A[R_X], ey = B[R_Y] - A[R_Y];
    double len = sqrt(ex * ex + ey * ey);
    double inv = len > 0.0 ? 1.0 / len : 0.0;
    double ux = ex * inv, uy = ey * inv;
    double mvx = 0.5 * (A[R_U] + B[R_U]), mvy = 0.5 * (A[R_V] + B[R_V]);
    double vt = mvx * ux + mvy * uy;
    double vn = -mvx * uy + mvy * ux;
    double ft = -0.5 * len * ct * fabs(vt) * vt;
    double fnn = -0.5 * len * cn * fabs(vn) * vn;
    __m128d g = _mm_set_pd(ft * uy + fnn * ux, ft * ux - fnn * uy);
    add_f(A, g);
    add_f(B, g);
}

/* drag_forces (sim_kernel.inl), four outline edges per iteration. The
 * scalar code's edge velocity 0.5 (v_a + v_b) is the same sum as
 * 0.5 (v_b + v_a) (IEEE addition commutes), taken from the records' sum. */
AVX2 static void drags(const SimWorld *w, double cn, double ct, double *r)
{
    double *const *ea = w->ko_ea, *const *eb = w->ko_eb;
    const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), half = _mm256_set1_pd(0.5);
    const __m256d mhalf = _mm256_set1_pd(-0.5), vcn = _mm256_set1_pd(cn), vct = _mm256_set1_pd(ct);
    const __m256d sign = _mm256_set1_pd(-0.0);
    const int ne = w->n_edges;
    int e = 0;
    for (; e + 4 <= ne; e += 4) {
        double *A0 = ea[e], *A1 = ea[e + 1], *A2 = ea[e + 2], *A3 = ea[e + 3];
        double *B0 = eb[e], *B1 = eb[e + 1], *B2 = eb[e + 2], *B3 = eb[e + 3];
        __m256d a0 = _mm256_load_pd(A0), a1 = _mm256_load_pd(A1), a2 = _mm256_load_pd(A2), a3 = _mm256_load_pd(A3);
        __m256d b0 = _mm256_load_pd(B0), b1 = _mm256_load_pd(B1), b2 = _mm256_load_pd(B2), b3 = _mm256_load_pd(B3);
        /* differences (positions) and sums (velocities), transposed */
        __m256d d0 = _mm256_sub_pd(b0, a0), d1 = _mm256_sub_pd(b1, a1), d2 = _mm256_sub_pd(b2, a2),
                d3 = _mm256_sub_pd(b3, a3);
        __m256d s0 = _mm256_add_pd(a0, b0), s1 = _mm256_add_pd(a1, b1), s2 = _mm256_add_pd(a2, b2),
                s3 = _mm256_add_pd(a3, b3);
        __m256d t0 = _mm256_unpacklo_pd(d0, d1), t1 = _mm256_unpackhi_pd(d0, d1);
        __m256d t2 = _mm256_unpacklo_pd(d2, d3), t3 = _mm256_unpackhi_pd(d2, d3);
        __m256d ex = _mm256_permute2f128_pd(t0, t2, 0x20), ey = _mm256_permute2f128_pd(t1, t3, 0x20);
        t0 = _mm256_unpacklo_pd(s0, s1), t1 = _mm256_unpackhi_pd(s0, s1);
        t2 = _mm256_unpacklo_pd(s2, s3), t3 = _mm256_unpackhi_pd(s2, s3);
        __m256d su = _mm256_permute2f128_pd(t0, t2, 0x31), sv = _mm256_permute2f128_pd(t1, t3, 0x31);
        __m256d len = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey)));
        __m256d inv = _mm256_and_pd(_mm256_cmp_pd(len, zero, _CMP_GT_OQ), _mm256_div_pd(one, len));
        __m256d ux = _mm256_mul_pd(ex, inv), uy = _mm256_mul_pd(ey, inv);
        __m256d mvx = _mm256_mul_pd(half, su), mvy = _mm256_mul_pd(half, sv);
        __m256d vt = _mm256_add_pd(_mm256_mul_pd(mvx, ux), _mm256_mul_pd(mvy, uy));
        __m256d vn = _mm256_add_pd(_mm256_mul_pd(_mm256_xor_pd(mvx, sign), uy), _mm256_mul_pd(mvy, ux));
        __m256d hl = _mm256_mul_pd(mhalf, len);
        __m256d ft = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(hl, vct), _mm256_andnot_pd(sign, vt)), vt);
        __m256d fnn = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(hl, vcn), _mm256_andnot_pd(sign, vn)), vn);
        __m256d gx = _mm256_sub_pd(_mm256_mul_pd(ft, ux), _mm256_mul_pd(fnn, uy));
        __m256d gy = _mm256_add_pd(_mm256_mul_pd(ft, uy), _mm256_mul_pd(fnn, ux));
        __m256d g02 = _mm256_unpacklo_pd(gx, gy), g13 = _mm256_unpackhi_pd(gx, gy);
        __m128d g0 = _mm256_castpd256_pd128(g02), g1 = _mm256_castpd256_pd128(g13);
        __m128d g2 = _mm256_extractf128_pd(g02, 1), g3 = _mm256_extractf128_pd(g13, 1);
        add_f(A0, g0);
        add_f(B0, g0);
        add_f(A1, g1);
        add_f(B1, g1);
        add_f(A2, g2);
        add_f(B2, g2);
        add_f(A3, g3);
        add_f(B3, g3);
    }
    for (; e < ne; e++)
        drag_one(w, e, cn, ct, r);
}

/* fx, fy from the records. */
AVX2 static void unpack(int n, const double *r, double *fx, double *fy)
{
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        const double *r0 = r + (size_t)i * R_SIZE;
        __m256d p01 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r0 + R_FX)),
                                           _mm_load_pd(r0 + R_SIZE + R_FX), 1);
        __m256d p23 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r0 + 2 * R_SIZE + R_FX)),
                                           _mm_load_pd(r0 + 3 * R_SIZE + R_FX), 1); /* x0 y0 x1 y1 | x2 y2 x3 y3 */
        __m256d x = _mm256_unpacklo_pd(p01, p23), y = _mm256_unpackhi_pd(p01, p23); /* x0 x2 x1 x3 */
        _mm256_storeu_pd(fx + i, _mm256_permute4x64_pd(x, _MM_SHUFFLE(3, 1, 2, 0)));
        _mm256_storeu_pd(fy + i, _mm256_permute4x64_pd(y, _MM_SHUFFLE(3, 1, 2, 0)));
    }
    for (; i < n; i++) {
        fx[i] = r[(size_t)i * R_SIZE + R_FX];
        fy[i] = r[(size_t)i * R_SIZE + R_FY];
    }
}

AVX2 void sim_kernel_avx2(const SimWorld *w, unsigned terms, const SimParams *p, double k, double c,
                          const double *px, const double *py, const double *vx, const double *vy, double *fx,
                          double *fy)
{
    const double ka = p->k_area;
    double *r = w->kr;
    int start = START_ZERO;
    double gx = 0.0, gy = 0.0;
    if ((terms & (SIM_TERM_SLOPE | SIM_TERM_BUOYANCY)) && (terms & SIM_TERM_GRAVITY)) {
        start = START_VECTOR;
        sim_gravity_vector(p, terms, &gx, &gy);
    } else if (terms & SIM_TERM_GRAVITY) {
        start = START_DOWN;
        gy = p->gravity;
    }
    if (start == START_ZERO && !(terms & SIM_TERM_ACTUATION))
        pack_still(w, px, py, vx, vy, r);
    else
        pack(w, start, gx, gy, px, py, vx, vy, r);
    if (terms & SIM_TERM_SPRING)
        springs(w, (terms & SIM_TERM_ACTUATION) != 0, k, c, r);
    if (terms & SIM_TERM_AREA)
        areas(w, ka, r);
    if (terms & SIM_TERM_DRAG)
        drags(w, p->drag_normal, p->drag_tangential, r);
    if (!(terms & SIM_KERNEL_RECORDS))
        unpack(w->n_nodes, r, fx, fy);
}

/* The disc step's pass after sim_kernel_avx2 with SIM_KERNEL_RECORDS:
 * unpack's fx, fy from the records, then sim_nodes_avx2's VISCOUS | DRIFT
 * pass on them, node by node the same operations; with bound, also
 * sim_bounded_avx2's sum over the new state (the same additions in the
 * same order, so the same answer), else 0. */
AVX2 int sim_disc_nodes_avx2(SimWorld *w, double h, double hg, int bound)
{
    const double *r = w->kr;
    const int n = w->n_nodes;
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy, *fx = w->fx, *fy = w->fy;
    const double *inv_mass = w->inv_mass;
    const __m256d vh = _mm256_set1_pd(h), vhg = _mm256_set1_pd(hg), one = _mm256_set1_pd(1.0);
    const __m256d mag = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    __m256d acc = _mm256_setzero_pd();
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        const double *r0 = r + (size_t)i * R_SIZE;
        __m256d p01 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r0 + R_FX)),
                                           _mm_load_pd(r0 + R_SIZE + R_FX), 1);
        __m256d p23 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r0 + 2 * R_SIZE + R_FX)),
                                           _mm_load_pd(r0 + 3 * R_SIZE + R_FX), 1);
        __m256d f_x = _mm256_permute4x64_pd(_mm256_unpacklo_pd(p01, p23), _MM_SHUFFLE(3, 1, 2, 0));
        __m256d f_y = _mm256_permute4x64_pd(_mm256_unpackhi_pd(p01, p23), _MM_SHUFFLE(3, 1, 2, 0));
        _mm256_storeu_pd(fx + i, f_x);
        _mm256_storeu_pd(fy + i, f_y);
        __m256d u = _mm256_loadu_pd(vx + i), v = _mm256_loadu_pd(vy + i);
        __m256d im = _mm256_loadu_pd(inv_mass + i);
        u = _mm256_add_pd(u, _mm256_mul_pd(_mm256_mul_pd(vh, f_x), im));
        v = _mm256_add_pd(v, _mm256_mul_pd(_mm256_mul_pd(vh, f_y), im));
        __m256d d = _mm256_div_pd(one, _mm256_add_pd(one, _mm256_mul_pd(vhg, im)));
        u = _mm256_mul_pd(u, d);
        v = _mm256_mul_pd(v, d);
        _mm256_storeu_pd(vx + i, u);
        _mm256_storeu_pd(vy + i, v);
        __m256d x = _mm256_add_pd(_mm256_loadu_pd(px + i), _mm256_mul_pd(vh, u));
        __m256d y = _mm256_add_pd(_mm256_loadu_pd(py + i), _mm256_mul_pd(vh, v));
        _mm256_storeu_pd(px + i, x);
        _mm256_storeu_pd(py + i, y);
        if (bound) {
            __m256d a = _mm256_add_pd(_mm256_and_pd(x, mag), _mm256_and_pd(y, mag));
            __m256d b = _mm256_add_pd(_mm256_and_pd(u, mag), _mm256_and_pd(v, mag));
            acc = _mm256_add_pd(acc, _mm256_add_pd(a, b));
        }
    }
    double sum = 0.0;
    for (; i < n; i++) {
        fx[i] = r[(size_t)i * R_SIZE + R_FX];
        fy[i] = r[(size_t)i * R_SIZE + R_FY];
        double im = inv_mass[i];
        double u = vx[i] + h * fx[i] * im, v = vy[i] + h * fy[i] * im;
        double d = 1.0 / (1.0 + hg * im);
        u = u * d;
        v = v * d;
        vx[i] = u;
        vy[i] = v;
        px[i] += h * u;
        py[i] += h * v;
        if (bound)
            sum += fabs(px[i]) + fabs(py[i]) + fabs(vx[i]) + fabs(vy[i]);
    }
    if (!bound)
        return 0;
    double l[4];
    _mm256_storeu_pd(l, acc);
    sum += (l[0] + l[1]) + (l[2] + l[3]);
    return sum < 1e300;
}

/* run_euler's pass over the nodes after the forces (step.c), four nodes
 * at a time; `what` is a set of SIM_NODES_*: the kick v += h f / m (or,
 * with VISCOUS, v = (v + h f / m) / (1 + hg / m)), the ground's impulse and
 * friction (ground_contact: the branch is a blend of both outcomes, the
 * lanes that touch taking the scalar code's operations), the drift
 * x += h v. */
AVX2 void sim_nodes_avx2(SimWorld *w, unsigned what, double h, double hg, double mu, const SimRigid *rigid)
{
    const SimRigid rg = rigid ? *rigid : (SimRigid){0};
    const __m256d rcx = _mm256_set1_pd(rg.cx), rcy = _mm256_set1_pd(rg.cy), rux = _mm256_set1_pd(rg.ux);
    const __m256d ruy = _mm256_set1_pd(rg.uy), rom = _mm256_set1_pd(rg.om), rf = _mm256_set1_pd(rg.f);
    const int n = w->n_nodes;
    double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy;
    const double *fx = w->fx, *fy = w->fy, *inv_mass = w->inv_mass;
    const __m256d vh = _mm256_set1_pd(h), vhg = _mm256_set1_pd(hg), vmu = _mm256_set1_pd(mu);
    const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd(), sign = _mm256_set1_pd(-0.0);
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d u = _mm256_loadu_pd(vx + i), v = _mm256_loadu_pd(vy + i);
        if (what & (SIM_NODES_KICK | SIM_NODES_VISCOUS)) {
            __m256d im = _mm256_loadu_pd(inv_mass + i);
            u = _mm256_add_pd(u, _mm256_mul_pd(_mm256_mul_pd(vh, _mm256_loadu_pd(fx + i)), im));
            v = _mm256_add_pd(v, _mm256_mul_pd(_mm256_mul_pd(vh, _mm256_loadu_pd(fy + i)), im));
            if (what & SIM_NODES_VISCOUS) {
                __m256d d = _mm256_div_pd(one, _mm256_add_pd(one, _mm256_mul_pd(vhg, im)));
                u = _mm256_mul_pd(u, d);
                v = _mm256_mul_pd(v, d);
            }
        }
        __m256d y = _mm256_loadu_pd(py + i);
        if (what & SIM_NODES_RELAX) { /* body_relax */
            __m256d x = _mm256_loadu_pd(px + i);
            __m256d gx = _mm256_sub_pd(rux, _mm256_mul_pd(rom, _mm256_sub_pd(y, rcy)));
            __m256d gy = _mm256_add_pd(ruy, _mm256_mul_pd(rom, _mm256_sub_pd(x, rcx)));
            u = _mm256_add_pd(gx, _mm256_mul_pd(_mm256_sub_pd(u, gx), rf));
            v = _mm256_add_pd(gy, _mm256_mul_pd(_mm256_sub_pd(v, gy), rf));
        }
        if (what & SIM_NODES_GROUND) {
            __m256d y_end = _mm256_add_pd(y, _mm256_mul_pd(vh, v));
            __m256d touch = _mm256_cmp_pd(y_end, zero, _CMP_LT_OQ);
            if (_mm256_movemask_pd(touch)) {
                __m256d J = _mm256_div_pd(_mm256_xor_pd(y_end, sign), vh);
                __m256d dv = _mm256_mul_pd(vmu, J), au = _mm256_andnot_pd(sign, u);
                __m256d nu = _mm256_and_pd(_mm256_cmp_pd(au, dv, _CMP_GT_OQ), _mm256_sub_pd(au, dv));
                __m256d un = _mm256_blendv_pd(nu, _mm256_xor_pd(nu, sign), _mm256_cmp_pd(u, zero, _CMP_LT_OQ));
                v = _mm256_blendv_pd(v, _mm256_add_pd(v, J), touch);
                u = _mm256_blendv_pd(u, un, touch);
            }
        }
        _mm256_storeu_pd(vx + i, u);
        _mm256_storeu_pd(vy + i, v);
        if (what & SIM_NODES_DRIFT) {
            _mm256_storeu_pd(px + i, _mm256_add_pd(_mm256_loadu_pd(px + i), _mm256_mul_pd(vh, u)));
            _mm256_storeu_pd(py + i, _mm256_add_pd(y, _mm256_mul_pd(vh, v)));
        }
    }
    for (; i < n; i++) {
        double u = vx[i], v = vy[i];
        if (what & (SIM_NODES_KICK | SIM_NODES_VISCOUS)) {
            double im = inv_mass[i];
            u = u + h * fx[i] * im;
            v = v + h * fy[i] * im;
            if (what & SIM_NODES_VISCOUS) {
                double d = 1.0 / (1.0 + hg * im);
                u = u * d;
                v = v * d;
            }
        }
        if (what & SIM_NODES_RELAX)
            body_relax(&rg, px[i], py[i], &u, &v);
        if (what & SIM_NODES_GROUND)
            ground_contact(mu, h, py[i] + h * v, &u, &v);
        vx[i] = u;
        vy[i] = v;
        if (what & SIM_NODES_DRIFT) {
            px[i] += h * u;
            py[i] += h * v;
        }
    }
}

/* body_rigid's sums (sim_kernel.inl): mass, mass-weighted positions and
 * velocities; the products of four nodes at a time, each sum taking them
 * one by one in node order (the scalar loop's additions). s: M, cx, cy,
 * ux, uy, not yet divided by M. */
AVX2 void sim_sums_avx2(const SimWorld *w, const double *px, const double *py, const double *vx,
                        const double *vy, double s[5])
{
    const int n = w->n_nodes;
    double M = 0.0, cx = 0.0, cy = 0.0, ux = 0.0, uy = 0.0;
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d m = _mm256_loadu_pd(w->mass + i);
        double a[4], b[4], c[4], d[4], e[4];
        _mm256_storeu_pd(a, m);
        _mm256_storeu_pd(b, _mm256_mul_pd(m, _mm256_loadu_pd(px + i)));
        _mm256_storeu_pd(c, _mm256_mul_pd(m, _mm256_loadu_pd(py + i)));
        _mm256_storeu_pd(d, _mm256_mul_pd(m, _mm256_loadu_pd(vx + i)));
        _mm256_storeu_pd(e, _mm256_mul_pd(m, _mm256_loadu_pd(vy + i)));
        for (int j = 0; j < 4; j++) {
            M += a[j];
            cx += b[j];
            cy += c[j];
            ux += d[j];
            uy += e[j];
        }
    }
    for (; i < n; i++) {
        double m = w->mass[i];
        M += m;
        cx += m * px[i];
        cy += m * py[i];
        ux += m * vx[i];
        uy += m * vy[i];
    }
    s[0] = M, s[1] = cx, s[2] = cy, s[3] = ux, s[4] = uy;
}

/* body_rigid's moment loop (sim_kernel.inl): the terms of four nodes at
 * a time, added to L and I one by one in node order. */
AVX2 void sim_moments_avx2(const SimWorld *w, const double *px, const double *py, const double *vx,
                           const double *vy, double cx, double cy, double ux, double uy, double *L, double *I)
{
    const int n = w->n_nodes;
    const __m256d vcx = _mm256_set1_pd(cx), vcy = _mm256_set1_pd(cy), vux = _mm256_set1_pd(ux);
    const __m256d vuy = _mm256_set1_pd(uy);
    double l = 0.0, in = 0.0;
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d m = _mm256_loadu_pd(w->mass + i);
        __m256d rx = _mm256_sub_pd(_mm256_loadu_pd(px + i), vcx), ry = _mm256_sub_pd(_mm256_loadu_pd(py + i), vcy);
        __m256d tl = _mm256_mul_pd(m, _mm256_sub_pd(_mm256_mul_pd(rx, _mm256_sub_pd(_mm256_loadu_pd(vy + i), vuy)),
                                                    _mm256_mul_pd(ry, _mm256_sub_pd(_mm256_loadu_pd(vx + i), vux))));
        __m256d ti = _mm256_mul_pd(m, _mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(ry, ry)));
        double a[4], b[4];
        _mm256_storeu_pd(a, tl);
        _mm256_storeu_pd(b, ti);
        l += a[0], in += b[0];
        l += a[1], in += b[1];
        l += a[2], in += b[2];
        l += a[3], in += b[3];
    }
    for (; i < n; i++) {
        double m = w->mass[i], rx = px[i] - cx, ry = py[i] - cy;
        l += m * (rx * (vy[i] - uy) - ry * (vx[i] - ux));
        in += m * (rx * rx + ry * ry);
    }
    *L = l, *I = in;
}

/* osc_rotate_act (step.c) four nodes at a time. */
AVX2 void sim_osc_rotate_act_avx2(SimWorld *w, double amp)
{
    double *s = w->osc_s, *c = w->osc_c, *act = w->act;
    const double *rc = w->rot_c, *rs = w->rot_s;
    const int n = w->n_nodes;
    const __m256d va = _mm256_set1_pd(amp);
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d si = _mm256_loadu_pd(s + i), ci = _mm256_loadu_pd(c + i);
        __m256d rci = _mm256_loadu_pd(rc + i), rsi = _mm256_loadu_pd(rs + i);
        __m256d s1 = _mm256_add_pd(_mm256_mul_pd(si, rci), _mm256_mul_pd(ci, rsi));
        __m256d c1 = _mm256_sub_pd(_mm256_mul_pd(ci, rci), _mm256_mul_pd(si, rsi));
        _mm256_storeu_pd(s + i, s1);
        _mm256_storeu_pd(c + i, c1);
        _mm256_storeu_pd(act + i, _mm256_mul_pd(va, s1));
    }
    for (; i < n; i++) {
        double s1 = s[i] * rc[i] + c[i] * rs[i];
        double c1 = c[i] * rc[i] - s[i] * rs[i];
        s[i] = s1;
        c[i] = c1;
        act[i] = amp * s1;
    }
}

/* 1 when sum |x| + |y| + |vx| + |vy| over the nodes, summed in any
 * order, is below 1e300 (so every value is finite and no partial sum of
 * check_finite's can overflow: step.c's check_finite then knows its
 * answer), 0 otherwise (not finite, or too large to tell). Four nodes a
 * lane, no chain of additions longer than a quarter of the nodes. */
AVX2 int sim_bounded_avx2(const SimWorld *w)
{
    const double *px = w->px, *py = w->py, *vx = w->vx, *vy = w->vy;
    const int n = w->n_nodes;
    const __m256d mag = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    __m256d acc = _mm256_setzero_pd();
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        __m256d a = _mm256_add_pd(_mm256_and_pd(_mm256_loadu_pd(px + i), mag),
                                  _mm256_and_pd(_mm256_loadu_pd(py + i), mag));
        __m256d b = _mm256_add_pd(_mm256_and_pd(_mm256_loadu_pd(vx + i), mag),
                                  _mm256_and_pd(_mm256_loadu_pd(vy + i), mag));
        acc = _mm256_add_pd(acc, _mm256_add_pd(a, b));
    }
    double l[4], sum = 0.0;
    _mm256_storeu_pd(l, acc);
    for (; i < n; i++)
        sum += fabs(px[i]) + fabs(py[i]) + fabs(vx[i]) + fabs(vy[i]);
    sum += (l[0] + l[1]) + (l[2] + l[3]);
    return sum < 1e300;
}

/* collide.c's strip_scalar four nodes at a time: the same distance
 * arithmetic lane by lane (the clamp of s to [0, 1] as max and min, whose
 * definitions are the scalar code's selects, NaN and signed zeros
 * included), the tests as a mask, the kept nodes appended in lane order.
 * The last group's lanes past end are masked loads. */
AVX2 int sim_strip_avx2(const SimStrip *st, int lo, int end, int32_t *pn, int32_t *pe, int np, int cap)
{
    const __m256d ax = _mm256_set1_pd(st->ax), ay = _mm256_set1_pd(st->ay);
    const __m256d ex = _mm256_set1_pd(st->ex), ey = _mm256_set1_pd(st->ey), ie = _mm256_set1_pd(st->inv_ee);
    const __m256d q0 = _mm256_set1_pd(st->q0), q1 = _mm256_set1_pd(st->q1), r2 = _mm256_set1_pd(st->reach2);
    const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
    const __m128i va = _mm_set1_epi32(st->a), vb = _mm_set1_epi32(st->b);
    const __m128i lane = _mm_set_epi32(3, 2, 1, 0);
    for (int k = lo; k < end; k += 4) {
        __m128i in = _mm_cmpgt_epi32(_mm_set1_epi32(end - k), lane); /* lanes k + j < end */
        __m256i in64 = _mm256_cvtepi32_epi64(in);
        __m256d x = _mm256_maskload_pd(st->x + k, in64), y = _mm256_maskload_pd(st->y + k, in64);
        __m256d o = _mm256_maskload_pd(st->o + k, in64);
        __m128i id = _mm_maskload_epi32(st->ord + k, in);
        __m256d s = _mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(x, ax), ex),
                                                _mm256_mul_pd(_mm256_sub_pd(y, ay), ey)), ie);
        s = _mm256_min_pd(one, _mm256_max_pd(zero, s));
        __m256d dx = _mm256_sub_pd(x, _mm256_add_pd(ax, _mm256_mul_pd(s, ex)));
        __m256d dy = _mm256_sub_pd(y, _mm256_add_pd(ay, _mm256_mul_pd(s, ey)));
        __m256d d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        __m256d ok = _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(o, q0, _CMP_NLT_UQ), _mm256_cmp_pd(o, q1, _CMP_NGT_UQ)),
                                   _mm256_cmp_pd(d2, r2, _CMP_LT_OQ));
        __m128i ends = _mm_or_si128(_mm_cmpeq_epi32(id, va), _mm_cmpeq_epi32(id, vb));
        unsigned bits = (unsigned)_mm256_movemask_pd(ok) & (unsigned)_mm_movemask_ps(_mm_castsi128_ps(in)) &
                        ~(unsigned)_mm_movemask_ps(_mm_castsi128_ps(ends));
        while (bits) {
            int j = __builtin_ctz(bits);
            bits &= bits - 1;
            if (np < cap) {
                pn[np] = st->ord[k + j];
                pe[np] = st->e;
                np++;
            }
        }
    }
    return np;
}

#else

int sim_cpu_has_avx2(void)
{
    return 0;
}

void sim_kernel_avx2(const SimWorld *w, unsigned terms, const SimParams *p, double k, double c,
                     const double *px, const double *py, const double *vx, const double *vy, double *fx,
                     double *fy)
{
    (void)w, (void)terms, (void)p, (void)k, (void)c, (void)px, (void)py, (void)vx, (void)vy;
    (void)fx, (void)fy; /* never called: sim_world_create sets simd only where this is built */
}

void sim_nodes_avx2(SimWorld *w, unsigned what, double h, double hg, double mu, const SimRigid *rigid)
{
    (void)w, (void)what, (void)h, (void)hg, (void)mu, (void)rigid;
}

void sim_moments_avx2(const SimWorld *w, const double *px, const double *py, const double *vx,
                      const double *vy, double cx, double cy, double ux, double uy, double *L, double *I)
{
    (void)w, (void)px, (void)py, (void)vx, (void)vy, (void)cx, (void)cy, (void)ux, (void)uy;
    *L = *I = 0.0;
}

void sim_sums_avx2(const SimWorld *w, const double *px, const double *py, const double *vx,
                   const double *vy, double s[5])
{
    (void)w, (void)px, (void)py, (void)vx, (void)vy;
    s[0] = s[1] = s[2] = s[3] = s[4] = 0.0;
}

void sim_osc_rotate_act_avx2(SimWorld *w, double amp)
{
    (void)w, (void)amp;
}

int sim_bounded_avx2(const SimWorld *w)
{
    (void)w;
    return 0;
}

int sim_disc_nodes_avx2(SimWorld *w, double h, double hg, int bound)
{
    (void)w, (void)h, (void)hg, (void)bound;
    return 0;
}

int sim_strip_avx2(const SimStrip *st, int lo, int end, int32_t *pn, int32_t *pe, int np, int cap)
{
    (void)st, (void)lo, (void)end, (void)pn, (void)pe, (void)cap;
    return np;
}

#endif
