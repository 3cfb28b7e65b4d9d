/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev_mesh.c - mesh upkeep (see dev_mesh.h): one triangulation with its
 * adjacency kept for the whole development; the certificate that it is
 * the Delaunay triangulation of the current centres, with per-centre
 * budgets that let most steps skip it; hull ears and Lawson's flips to
 * mend it; vertex removal (flips empty the star) and insertion (split or
 * hull fan, then flips); CGAL when any of it cannot be certified. */
#include "dev_mesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif
/* the four-wide slack kernels (AVX2, chosen at run time) where GCC or
 * Clang builds for x86-64; -DDEV_MESH_AVX2=0 leaves them out */
#ifndef DEV_MESH_AVX2
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define DEV_MESH_AVX2 1
#else
#define DEV_MESH_AVX2 0
#endif
#endif
#if DEV_MESH_AVX2
#include <immintrin.h>
#endif

#include "worker/delaunay.h"

/* ---- predicates -----------------------------------------------------------
 * Each test must clear a margin of 1e-10 of its permanent (the sum of
 * absolute terms), far above the ~1e-15 rounding bound of the double
 * evaluation (Shewchuk's errboundA), so a passing test has the sign
 * CGAL's exact predicate gives. */
#define CERT_MARGIN 1e-10

/* orientation of (a, b, c): l - r > 0 for CCW; *perm = |l| + |r| */
static double orient(const double *x, const double *y, int a, int b, int c, double *perm)
{
    double l = (x[b] - x[a]) * (y[c] - y[a]), r = (y[b] - y[a]) * (x[c] - x[a]);
    *perm = fabs(l) + fabs(r);
    return l - r;
}

static inline __attribute__((always_inline)) int orient_ok(const double *x, const double *y, int a, int b,
                                                           int c)
{
    double perm, v = orient(x, y, a, b, c, &perm);
    return v > CERT_MARGIN * perm;
}

/* in-circle determinant of d against CCW (a, b, c): < 0 when d is
 * outside; *perm its permanent, *l2 the largest squared |a-d|, |b-d|,
 * |c-d|. Inlined: the watched tests evaluate it at every step, and as a
 * call it stored and reloaded perm and l2 there. */
static inline __attribute__((always_inline)) double incircle(const double *x, const double *y, int a, int b, int c, int d, double *perm,
                       double *l2)
{
    double adx = x[a] - x[d], ady = y[a] - y[d];
    double bdx = x[b] - x[d], bdy = y[b] - y[d];
    double cdx = x[c] - x[d], cdy = y[c] - y[d];
    double al = adx * adx + ady * ady, bl = bdx * bdx + bdy * bdy, cl = cdx * cdx + cdy * cdy;
    double t1 = bdx * cdy, t2 = cdx * bdy, t3 = cdx * ady, t4 = adx * cdy, t5 = adx * bdy,
           t6 = bdx * ady;
    *perm = al * (fabs(t1) + fabs(t2)) + bl * (fabs(t3) + fabs(t4)) + cl * (fabs(t5) + fabs(t6));
    double m = al > bl ? al : bl;
    *l2 = m > cl ? m : cl;
    return al * (t1 - t2) + bl * (t3 - t4) + cl * (t5 - t6);
}

/* d strictly outside the circumcircle of CCW (a, b, c). */
static int outside_ok(const double *x, const double *y, int a, int b, int c, int d)
{
    double perm, l2, det = incircle(x, y, a, b, c, d, &perm, &l2);
    return det < -CERT_MARGIN * perm;
}

/* ---- budgets ----------------------------------------------------------------
 * How far every point of a passing test may move (Euclidean distance eps
 * each) before its exact sign could change; by angles. An orientation
 * X(b - a, c - a) is |v| |w| sin(g), v = b - a, w = c - a, g the signed
 * angle from v to w; an in-circle determinant of d against (a, p, q) is
 * |a - p| |a - q| |d - p| |d - q| sin(A + B), A the signed angle at a
 * from q - a to p - a, B the one at d from p - d to q - d (an identity).
 * Either sign holds while the angle (sum) stays off the multiples of pi,
 * and it is at least |sin| = R / K away from them (R = |f| minus its
 * margin, which covers the rounding of f; K the product of the lengths).
 * A vector between two points that each move by eps or less turns by at
 * most asin(2 eps / l) (l its length), which is at most (pi/3) 2 eps / l
 * while 2 eps <= l/2; so the angle sum moves by at most
 * (2 pi / 3) eps sum(1 / l_i) <= (2 pi / 3) eps sqrt(k sum(1 / l_i^2))
 * over its k vectors (Cauchy-Schwarz). The sign holds for
 *   eps^2 <= 9 R^2 / (4 pi^2 k K^2 sum(1 / l_i^2)), eps <= min l_i / 4:
 *   orientation (k = 2): 9 R^2 / (8 pi^2 (|v|^2 + |w|^2));
 *   in-circle (k = 4): 9 R^2 / (16 pi^2 P3), P3 the sum of the products
 *     of three of the four squared lengths;
 * no roots needed. Nothing in this asks the points to have been where
 * they are at one time: a test's slack is taken at its centres'
 * references, each set when that centre was last budgeted, and holds
 * while every one of them is within eps of its own.
 * A link-length test (is |b - a|^2 <= link_len^2?) keeps its answer while
 * 2 eps < ||b - a| - link_len| - 1e-9 link_len (the computed length is
 * within 1e-15 of the exact one); ||b-a| - l| = ||b-a|^2 - l^2| / (|b-a| + l)
 * and |b-a| <= (|b-a|^2 + 1) / 2. The budgets are shrunk by 1e-6 of
 * themselves for the rounding of these formulas (a few units in the last
 * place each) and of the displacements. */
#define BUDGET_SHRINK (1.0 - 1e-6)
#define SLACK_ORIENT 0.11398   /* 9 / (8 pi^2) = 0.113986..., rounded down */
#define SLACK_INCIRCLE 0.05699 /* 9 / (16 pi^2) = 0.056993... */

static inline __attribute__((always_inline)) double slack2_orient(const double *x, const double *y, int a, int b, int c)
{
    double vx = x[b] - x[a], vy = y[b] - y[a], wx = x[c] - x[a], wy = y[c] - y[a];
    double l = vx * wy, rr = vy * wx, r = (l - rr) - CERT_MARGIN * (fabs(l) + fabs(rr));
    if (!(r > 0))
        return 0.0;
    double lv = vx * vx + vy * vy, lw = wx * wx + wy * wy;
    double e2 = SLACK_ORIENT * r * r / (lv + lw), cap = (lv < lw ? lv : lw) / 16.0;
    return e2 < cap ? e2 : cap;
}

static inline __attribute__((always_inline)) double slack2_incircle(const double *x, const double *y, int a, int b, int c, int d)
{
    double ux = x[a] - x[d], uy = y[a] - y[d];
    double vx = x[b] - x[d], vy = y[b] - y[d];
    double wx = x[c] - x[d], wy = y[c] - y[d];
    double lu = ux * ux + uy * uy, lv = vx * vx + vy * vy, lw = wx * wx + wy * wy;
    double t1 = vx * wy, t2 = wx * vy, t3 = wx * uy, t4 = ux * wy, t5 = ux * vy, t6 = vx * uy;
    double det = lu * (t1 - t2) + lv * (t3 - t4) + lw * (t5 - t6);
    double perm = lu * (fabs(t1) + fabs(t2)) + lv * (fabs(t3) + fabs(t4)) + lw * (fabs(t5) + fabs(t6));
    double r = -det - CERT_MARGIN * perm;
    if (!(r > 0))
        return 0.0;
    /* the quad's sides: a-b, a-c (u - v, u - w) and d-b, d-c (v, w) */
    double pvx = ux - vx, pvy = uy - vy, pwx = ux - wx, pwy = uy - wy;
    double l1 = pvx * pvx + pvy * pvy, l2 = pwx * pwx + pwy * pwy;
    double p3 = l1 * l2 * (lv + lw) + lv * lw * (l1 + l2);
    double e2 = SLACK_INCIRCLE * r * r / p3;
    double m12 = l1 < l2 ? l1 : l2, m34 = lv < lw ? lv : lw, cap = (m12 < m34 ? m12 : m34) / 16.0;
    return e2 < cap ? e2 : cap;
}

static double slack2_link(const double *x, const double *y, int p, int q, double lk)
{
    double ex = x[q] - x[p], ey = y[q] - y[p], d2 = ex * ex + ey * ey;
    double gap = fabs(d2 - lk * lk) / (0.5 * (d2 + 1.0) + lk) - 1e-9 * lk;
    return gap > 0 ? 0.25 * gap * gap : 0.0;
}

/* A side test's squared slack e2 with its link-length test p-q folded in
 * (lk > 0: the smaller of the two). */
static inline double with_link(const double *x, const double *y, int p, int q, double lk, double e2)
{
    if (!(lk > 0))
        return e2;
    double l2 = slack2_link(x, y, p, q, lk);
    return l2 < e2 ? l2 : e2;
}

/* ---- the slacks of many tests ----------------------------------------------
 * slack2_orient, slack2_incircle and slack2_link of the tests k < n
 * (centre indices a[k], b[k], ...) into out[k]: four tests at a time with
 * AVX2 where the CPU has it, then two at a time with SSE2 (m->slack_path
 * chooses: DEV_SLACKS_BEST, _SCALAR, _SSE2), each lane doing the scalar
 * function's IEEE operations in its order (no fused multiply-add:
 * -ffp-contract=off, and neither "avx2" nor SSE2 has one), its selects as
 * min (MINPD returns the second operand unless the first is smaller: the
 * scalar "p < q ? p : q") and its early return 0 as a mask, so the same
 * bits as the scalar functions, which take the rest
 * (test_dev_mesh_batched_slacks_equal_scalar_ones). */
#ifdef __SSE2__
static inline __m128d ld2(const double *v, const int32_t *i) { return _mm_set_pd(v[i[1]], v[i[0]]); }
static inline __m128d abs2(__m128d v) { return _mm_andnot_pd(_mm_set1_pd(-0.0), v); }
static inline __m128d sq2(__m128d a, __m128d b) { return _mm_add_pd(_mm_mul_pd(a, a), _mm_mul_pd(b, b)); }

static inline void slack2_orient2(const double *x, const double *y, const int32_t *a, const int32_t *b,
                                  const int32_t *c, double *out)
{
    __m128d xa = ld2(x, a), ya = ld2(y, a);
    __m128d vx = _mm_sub_pd(ld2(x, b), xa), vy = _mm_sub_pd(ld2(y, b), ya);
    __m128d wx = _mm_sub_pd(ld2(x, c), xa), wy = _mm_sub_pd(ld2(y, c), ya);
    __m128d l = _mm_mul_pd(vx, wy), rr = _mm_mul_pd(vy, wx);
    __m128d r = _mm_sub_pd(_mm_sub_pd(l, rr), _mm_mul_pd(_mm_set1_pd(CERT_MARGIN), _mm_add_pd(abs2(l), abs2(rr))));
    __m128d lv = sq2(vx, vy), lw = sq2(wx, wy);
    __m128d e2 = _mm_div_pd(_mm_mul_pd(_mm_mul_pd(_mm_set1_pd(SLACK_ORIENT), r), r), _mm_add_pd(lv, lw));
    __m128d cap = _mm_div_pd(_mm_min_pd(lv, lw), _mm_set1_pd(16.0));
    __m128d res = _mm_and_pd(_mm_cmpgt_pd(r, _mm_setzero_pd()), _mm_min_pd(e2, cap));
    _mm_storeu_pd(out, res);
}

static inline void slack2_incircle2(const double *x, const double *y, const int32_t *a, const int32_t *b,
                                    const int32_t *c, const int32_t *d, double *out)
{
    __m128d xd = ld2(x, d), yd = ld2(y, d);
    __m128d ux = _mm_sub_pd(ld2(x, a), xd), uy = _mm_sub_pd(ld2(y, a), yd);
    __m128d vx = _mm_sub_pd(ld2(x, b), xd), vy = _mm_sub_pd(ld2(y, b), yd);
    __m128d wx = _mm_sub_pd(ld2(x, c), xd), wy = _mm_sub_pd(ld2(y, c), yd);
    __m128d lu = sq2(ux, uy), lv = sq2(vx, vy), lw = sq2(wx, wy);
    __m128d t1 = _mm_mul_pd(vx, wy), t2 = _mm_mul_pd(wx, vy), t3 = _mm_mul_pd(wx, uy);
    __m128d t4 = _mm_mul_pd(ux, wy), t5 = _mm_mul_pd(ux, vy), t6 = _mm_mul_pd(vx, uy);
    __m128d det = _mm_add_pd(_mm_add_pd(_mm_mul_pd(lu, _mm_sub_pd(t1, t2)), _mm_mul_pd(lv, _mm_sub_pd(t3, t4))),
                             _mm_mul_pd(lw, _mm_sub_pd(t5, t6)));
    __m128d perm = _mm_add_pd(_mm_add_pd(_mm_mul_pd(lu, _mm_add_pd(abs2(t1), abs2(t2))),
                                         _mm_mul_pd(lv, _mm_add_pd(abs2(t3), abs2(t4)))),
                              _mm_mul_pd(lw, _mm_add_pd(abs2(t5), abs2(t6))));
    __m128d r = _mm_sub_pd(_mm_xor_pd(det, _mm_set1_pd(-0.0)), _mm_mul_pd(_mm_set1_pd(CERT_MARGIN), perm));
    __m128d l1 = sq2(_mm_sub_pd(ux, vx), _mm_sub_pd(uy, vy)), l2 = sq2(_mm_sub_pd(ux, wx), _mm_sub_pd(uy, wy));
    __m128d p3 = _mm_add_pd(_mm_mul_pd(_mm_mul_pd(l1, l2), _mm_add_pd(lv, lw)),
                            _mm_mul_pd(_mm_mul_pd(lv, lw), _mm_add_pd(l1, l2)));
    __m128d e2 = _mm_div_pd(_mm_mul_pd(_mm_mul_pd(_mm_set1_pd(SLACK_INCIRCLE), r), r), p3);
    __m128d cap = _mm_div_pd(_mm_min_pd(_mm_min_pd(l1, l2), _mm_min_pd(lv, lw)), _mm_set1_pd(16.0));
    __m128d res = _mm_and_pd(_mm_cmpgt_pd(r, _mm_setzero_pd()), _mm_min_pd(e2, cap));
    _mm_storeu_pd(out, res);
}

static inline void slack2_link2(const double *x, const double *y, const int32_t *p, const int32_t *q, double lk,
                                double *out)
{
    __m128d ex = _mm_sub_pd(ld2(x, q), ld2(x, p)), ey = _mm_sub_pd(ld2(y, q), ld2(y, p)), d2 = sq2(ex, ey);
    __m128d vl = _mm_set1_pd(lk);
    __m128d gap = _mm_sub_pd(_mm_div_pd(abs2(_mm_sub_pd(d2, _mm_set1_pd(lk * lk))),
                                        _mm_add_pd(_mm_mul_pd(_mm_set1_pd(0.5), _mm_add_pd(d2, _mm_set1_pd(1.0))), vl)),
                             _mm_set1_pd(1e-9 * lk));
    __m128d res = _mm_and_pd(_mm_cmpgt_pd(gap, _mm_setzero_pd()),
                             _mm_mul_pd(_mm_mul_pd(_mm_set1_pd(0.25), gap), gap));
    _mm_storeu_pd(out, _mm_min_pd(res, _mm_loadu_pd(out))); /* with_link's "l2 < e2 ? l2 : e2" */
}
#endif

#if DEV_MESH_AVX2
#define AVX2 __attribute__((target("avx2")))
AVX2 static inline __m256d ld4(const double *v, const int32_t *i)
{
    return _mm256_set_pd(v[i[3]], v[i[2]], v[i[1]], v[i[0]]);
}
AVX2 static inline __m256d abs4(__m256d v) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), v); }
AVX2 static inline __m256d sq4(__m256d a, __m256d b)
{
    return _mm256_add_pd(_mm256_mul_pd(a, a), _mm256_mul_pd(b, b));
}
AVX2 static inline __m256d gt0(__m256d v) { return _mm256_cmp_pd(v, _mm256_setzero_pd(), _CMP_GT_OQ); }

AVX2 static void slack2_orient4(const double *x, const double *y, const int32_t *a, const int32_t *b,
                                const int32_t *c, double *out)
{
    __m256d xa = ld4(x, a), ya = ld4(y, a);
    __m256d vx = _mm256_sub_pd(ld4(x, b), xa), vy = _mm256_sub_pd(ld4(y, b), ya);
    __m256d wx = _mm256_sub_pd(ld4(x, c), xa), wy = _mm256_sub_pd(ld4(y, c), ya);
    __m256d l = _mm256_mul_pd(vx, wy), rr = _mm256_mul_pd(vy, wx);
    __m256d r = _mm256_sub_pd(_mm256_sub_pd(l, rr),
                              _mm256_mul_pd(_mm256_set1_pd(CERT_MARGIN), _mm256_add_pd(abs4(l), abs4(rr))));
    __m256d lv = sq4(vx, vy), lw = sq4(wx, wy);
    __m256d e2 = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(SLACK_ORIENT), r), r), _mm256_add_pd(lv, lw));
    __m256d cap = _mm256_div_pd(_mm256_min_pd(lv, lw), _mm256_set1_pd(16.0));
    _mm256_storeu_pd(out, _mm256_and_pd(gt0(r), _mm256_min_pd(e2, cap)));
}

AVX2 static void slack2_incircle4(const double *x, const double *y, const int32_t *a, const int32_t *b,
                                  const int32_t *c, const int32_t *d, double *out)
{
    __m256d xd = ld4(x, d), yd = ld4(y, d);
    __m256d ux = _mm256_sub_pd(ld4(x, a), xd), uy = _mm256_sub_pd(ld4(y, a), yd);
    __m256d vx = _mm256_sub_pd(ld4(x, b), xd), vy = _mm256_sub_pd(ld4(y, b), yd);
    __m256d wx = _mm256_sub_pd(ld4(x, c), xd), wy = _mm256_sub_pd(ld4(y, c), yd);
    __m256d lu = sq4(ux, uy), lv = sq4(vx, vy), lw = sq4(wx, wy);
    __m256d t1 = _mm256_mul_pd(vx, wy), t2 = _mm256_mul_pd(wx, vy), t3 = _mm256_mul_pd(wx, uy);
    __m256d t4 = _mm256_mul_pd(ux, wy), t5 = _mm256_mul_pd(ux, vy), t6 = _mm256_mul_pd(vx, uy);
    __m256d det = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(lu, _mm256_sub_pd(t1, t2)), _mm256_mul_pd(lv, _mm256_sub_pd(t3, t4))),
        _mm256_mul_pd(lw, _mm256_sub_pd(t5, t6)));
    __m256d perm = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(lu, _mm256_add_pd(abs4(t1), abs4(t2))),
                                               _mm256_mul_pd(lv, _mm256_add_pd(abs4(t3), abs4(t4)))),
                                 _mm256_mul_pd(lw, _mm256_add_pd(abs4(t5), abs4(t6))));
    __m256d r = _mm256_sub_pd(_mm256_xor_pd(det, _mm256_set1_pd(-0.0)), _mm256_mul_pd(_mm256_set1_pd(CERT_MARGIN), perm));
    __m256d l1 = sq4(_mm256_sub_pd(ux, vx), _mm256_sub_pd(uy, vy));
    __m256d l2 = sq4(_mm256_sub_pd(ux, wx), _mm256_sub_pd(uy, wy));
    __m256d p3 = _mm256_add_pd(_mm256_mul_pd(_mm256_mul_pd(l1, l2), _mm256_add_pd(lv, lw)),
                               _mm256_mul_pd(_mm256_mul_pd(lv, lw), _mm256_add_pd(l1, l2)));
    __m256d e2 = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(SLACK_INCIRCLE), r), r), p3);
    __m256d cap = _mm256_div_pd(_mm256_min_pd(_mm256_min_pd(l1, l2), _mm256_min_pd(lv, lw)), _mm256_set1_pd(16.0));
    _mm256_storeu_pd(out, _mm256_and_pd(gt0(r), _mm256_min_pd(e2, cap)));
}

AVX2 static void slack2_link4(const double *x, const double *y, const int32_t *p, const int32_t *q, double lk,
                              double *out)
{
    __m256d ex = _mm256_sub_pd(ld4(x, q), ld4(x, p)), ey = _mm256_sub_pd(ld4(y, q), ld4(y, p)), d2 = sq4(ex, ey);
    __m256d den = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_add_pd(d2, _mm256_set1_pd(1.0))),
                                _mm256_set1_pd(lk));
    __m256d gap = _mm256_sub_pd(_mm256_div_pd(abs4(_mm256_sub_pd(d2, _mm256_set1_pd(lk * lk))), den),
                                _mm256_set1_pd(1e-9 * lk));
    __m256d res = _mm256_and_pd(gt0(gap), _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(0.25), gap), gap));
    _mm256_storeu_pd(out, _mm256_min_pd(res, _mm256_loadu_pd(out))); /* as slack2_link2 */
}

/* the AVX2 loops: the tests k < n four at a time; returns the first k left */
AVX2 static int slack2_orient_avx2(const double *x, const double *y, const int32_t *a, const int32_t *b,
                                   const int32_t *c, int n, double *out)
{
    int k = 0;
    for (; k + 4 <= n; k += 4)
        slack2_orient4(x, y, a + k, b + k, c + k, out + k);
    return k;
}

AVX2 static int slack2_incircle_avx2(const double *x, const double *y, const int32_t *a, const int32_t *b,
                                     const int32_t *c, const int32_t *d, int n, double *out)
{
    int k = 0;
    for (; k + 4 <= n; k += 4)
        slack2_incircle4(x, y, a + k, b + k, c + k, d + k, out + k);
    return k;
}

AVX2 static int slack2_link_avx2(const double *x, const double *y, const int32_t *p, const int32_t *q, double lk,
                                 int n, double *out)
{
    int k = 0;
    for (; k + 4 <= n; k += 4)
        slack2_link4(x, y, p + k, q + k, lk, out + k);
    return k;
}
#endif

static void slack2_orient_n(const DevMesh *m, const double *x, const double *y, const int32_t *a, const int32_t *b,
                            const int32_t *c, int n, double *out)
{
    int k = 0;
#if DEV_MESH_AVX2
    if (m->slack_path == DEV_SLACKS_BEST && m->has_avx2)
        k = slack2_orient_avx2(x, y, a, b, c, n, out);
#endif
#ifdef __SSE2__
    if (m->slack_path != DEV_SLACKS_SCALAR)
        for (; k + 2 <= n; k += 2)
            slack2_orient2(x, y, a + k, b + k, c + k, out + k);
#endif
    (void)m;
    for (; k < n; k++)
        out[k] = slack2_orient(x, y, a[k], b[k], c[k]);
}

static void slack2_incircle_n(const DevMesh *m, const double *x, const double *y, const int32_t *a,
                              const int32_t *b, const int32_t *c, const int32_t *d, int n, double *out)
{
    int k = 0;
#if DEV_MESH_AVX2
    if (m->slack_path == DEV_SLACKS_BEST && m->has_avx2)
        k = slack2_incircle_avx2(x, y, a, b, c, d, n, out);
#endif
#ifdef __SSE2__
    if (m->slack_path != DEV_SLACKS_SCALAR)
        for (; k + 2 <= n; k += 2)
            slack2_incircle2(x, y, a + k, b + k, c + k, d + k, out + k);
#endif
    (void)m;
    for (; k < n; k++)
        out[k] = slack2_incircle(x, y, a[k], b[k], c[k], d[k]);
}

/* out[k] = with_link(p[k], q[k], lk, out[k]): the link slacks' kernels
 * take the minimum as they store */
static void with_link_n(const DevMesh *m, const double *x, const double *y, const int32_t *p, const int32_t *q,
                        double lk, int n, double *out)
{
    if (!(lk > 0))
        return;
    int k = 0;
#if DEV_MESH_AVX2
    if (m->slack_path == DEV_SLACKS_BEST && m->has_avx2)
        k = slack2_link_avx2(x, y, p, q, lk, n, out);
#endif
#ifdef __SSE2__
    if (m->slack_path != DEV_SLACKS_SCALAR)
        for (; k + 2 <= n; k += 2)
            slack2_link2(x, y, p + k, q + k, lk, out + k);
#endif
    (void)m;
    for (; k < n; k++)
        out[k] = with_link(x, y, p[k], q[k], lk, out[k]);
}

/* ---- adjacency helpers ------------------------------------------------------ */

/* A triangle changed by a mend: its tests are watched afterwards. */
static void mark_dirty(DevMesh *m, int t)
{
    if (t >= 0 && !m->isdirty[t] && m->n_dirty < m->tri_cap) {
        m->isdirty[t] = 1;
        m->dirty[m->n_dirty++] = t;
    }
}

static void clear_dirty(DevMesh *m)
{
    for (int i = 0; i < m->n_dirty; i++)
        m->isdirty[m->dirty[i]] = 0;
    m->n_dirty = 0;
}

/* (j + 1) % 3 and (j + 2) % 3 for j in 0..2, without the division */
static inline int next3(int j) { return j == 2 ? 0 : j + 1; }
static inline int prev3(int j) { return j == 0 ? 2 : j - 1; }

static int index_in(const int32_t *t, int v)
{
    return t[0] == v ? 0 : t[1] == v ? 1 : t[2] == v ? 2 : -1;
}

/* side of triangle o that faces triangle t, or -1 */
static int side_facing(const DevMesh *m, int o, int t)
{
    const int32_t *n = &m->nb[3 * o];
    return n[0] == t ? 0 : n[1] == t ? 1 : n[2] == t ? 2 : -1;
}

static void replace_nb(DevMesh *m, int o, int from, int to)
{
    if (o < 0)
        return;
    int s = side_facing(m, o, from);
    if (s >= 0)
        m->nb[3 * o + s] = to;
    mark_dirty(m, o);
}

/* The hull side after hull side (t, k) (it runs from tri[3t+k+1] to
 * w = tri[3t+k+2], CCW): turn around w until the side leaving w on the
 * hull. Returns its triangle, *ks its side; -1 if the walk fails. */
static int hull_next(const DevMesh *m, int t, int k, int *ks)
{
    int w = m->tri[3 * t + prev3(k)];
    for (int guard = 0; guard < m->n_tri + 2; guard++) {
        int j = index_in(&m->tri[3 * t], w);
        if (j < 0)
            return -1;
        int s = prev3(j); /* side (w, tri[j+1]) */
        int o = m->nb[3 * t + s];
        if (o < 0) {
            *ks = s;
            return t;
        }
        t = o;
    }
    return -1;
}

/* The hull side before hull side (t, k): turn around u = tri[3t+k+1]. */
static int hull_prev(const DevMesh *m, int t, int k, int *ks)
{
    int u = m->tri[3 * t + next3(k)];
    for (int guard = 0; guard < m->n_tri + 2; guard++) {
        int j = index_in(&m->tri[3 * t], u);
        if (j < 0)
            return -1;
        int s = next3(j); /* side (tri[j+2], u) */
        int o = m->nb[3 * t + s];
        if (o < 0) {
            *ks = s;
            return t;
        }
        t = o;
    }
    return -1;
}

static void rebuild_vtri(DevMesh *m)
{
    m->vtri_ok = 1;
    for (int v = 0; v < m->n_vert; v++)
        m->vtri[v] = -1;
    for (int t = 0; t < m->n_tri; t++)
        if (m->tri[3 * t] >= 0)
            for (int k = 0; k < 3; k++)
                m->vtri[m->tri[3 * t + k]] = t;
}

/* A free slot (a dead triangle's, else a new one), or -1. */
static int new_tri(DevMesh *m)
{
    int t = m->n_free > 0 ? m->freet[--m->n_free] : m->n_tri < m->tri_cap ? m->n_tri++ : -1;
    if (t >= 0)
        m->n_live++;
    return t;
}

/* Triangle t is gone (tri[3t] < 0); its slot is free. */
static void kill_tri(DevMesh *m, int t)
{
    m->tri[3 * t] = -1;
    m->vtri_ok = 0; /* its centres may still name it */
    m->freet[m->n_free++] = t;
    m->n_live--;
    mark_dirty(m, t);
}

static void set_tri(DevMesh *m, int t, int a, int b, int c, int na, int nb, int nc)
{
    mark_dirty(m, t);
    m->tri[3 * t] = a;
    m->tri[3 * t + 1] = b;
    m->tri[3 * t + 2] = c;
    m->nb[3 * t] = na;
    m->nb[3 * t + 1] = nb;
    m->nb[3 * t + 2] = nc;
    m->vtri[a] = m->vtri[b] = m->vtri[c] = t;
}

/* ---- the sorted edge list, kept through flips ---------------------------------
 * Edge (a, b), a < b, sits at the first index whose pair is not below it
 * (binary search); a removal or an insertion moves the rest by one. When
 * the list is stale anyway (a vertex taken out or put in), nothing. */
static int edge_lower(const DevMesh *m, int a, int b)
{
    int lo = 0, hi = m->n_edges;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (m->ea[mid] < a || (m->ea[mid] == a && m->eb[mid] < b))
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

static void edge_remove(DevMesh *m, int u, int v)
{
    if (m->edges_stale)
        return;
    int a = u < v ? u : v, b = u < v ? v : u, i = edge_lower(m, a, b);
    if (i >= m->n_edges || m->ea[i] != a || m->eb[i] != b) {
        m->edges_stale = 1; /* not there: list it again */
        return;
    }
    size_t rest = (size_t)(m->n_edges - i - 1) * sizeof *m->ea;
    memmove(&m->ea[i], &m->ea[i + 1], rest);
    memmove(&m->eb[i], &m->eb[i + 1], rest);
    m->n_edges--;
}

static void edge_add(DevMesh *m, int u, int v)
{
    if (m->edges_stale)
        return;
    int a = u < v ? u : v, b = u < v ? v : u, i = edge_lower(m, a, b);
    if (m->n_edges >= m->edge_cap || (i < m->n_edges && m->ea[i] == a && m->eb[i] == b)) {
        m->edges_stale = 1;
        return;
    }
    size_t rest = (size_t)(m->n_edges - i) * sizeof *m->ea;
    memmove(&m->ea[i + 1], &m->ea[i], rest);
    memmove(&m->eb[i + 1], &m->eb[i], rest);
    m->ea[i] = a;
    m->eb[i] = b;
    m->n_edges++;
}

/* ---- Lawson's flips ----------------------------------------------------------- */

static int push(DevMesh *m, int *top, int t, int k)
{
    if (*top >= 6 * m->tri_cap)
        return -1;
    m->stack[(*top)++] = 3 * t + k;
    return 0;
}

/* Flips the side k of t (a = tri[k], side (b, c), apex d across):
 * t = (a, b, d), o = (a, d, c). 0, or -1 when either new triangle is not
 * strictly positive. Pushes the four outer sides. */
static int flip(DevMesh *m, const double *x, const double *y, int t, int k, int *top)
{
    int o = m->nb[3 * t + k];
    int j = side_facing(m, o, t);
    if (o < 0 || j < 0)
        return -1;
    int a = m->tri[3 * t + k], b = m->tri[3 * t + next3(k)], c = m->tri[3 * t + prev3(k)];
    int d = m->tri[3 * o + j];
    if (!orient_ok(x, y, a, b, d) || !orient_ok(x, y, a, d, c))
        return -1;
    int n_ca = m->nb[3 * t + next3(k)], n_ab = m->nb[3 * t + prev3(k)];
    int n_bd = m->nb[3 * o + next3(j)], n_dc = m->nb[3 * o + prev3(j)];
    set_tri(m, t, a, b, d, n_bd, o, n_ab);
    set_tri(m, o, a, d, c, n_dc, n_ca, t);
    replace_nb(m, n_bd, o, t);
    replace_nb(m, n_ca, t, o);
    edge_remove(m, b, c);
    edge_add(m, a, d);
    m->n_flips++;
    if (push(m, top, t, 0) || push(m, top, t, 2) || push(m, top, o, 0) || push(m, top, o, 1))
        return -1;
    return 0;
}

/* Tests every pushed side: locally Delaunay, or flipped when the apex is
 * clearly inside. 0 when the stack empties, -1 on a doubtful test, a
 * failed flip or too many flips. */
static int lawson(DevMesh *m, const double *x, const double *y, int top)
{
    long budget = 8L * m->tri_cap + 64;
    while (top > 0) {
        int e = m->stack[--top], t = e / 3, k = e % 3;
        if (t >= m->n_tri || m->tri[3 * t] < 0)
            continue;
        int o = m->nb[e];
        if (o < 0)
            continue;
        int j = side_facing(m, o, t);
        if (j < 0)
            return -1;
        int a = m->tri[e], b = m->tri[3 * t + next3(k)], c = m->tri[3 * t + prev3(k)];
        double perm, l2, det = incircle(x, y, a, b, c, m->tri[3 * o + j], &perm, &l2);
        if (det < -CERT_MARGIN * perm)
            continue;
        if (!(det > CERT_MARGIN * perm) || --budget < 0)
            return -1; /* co-circular within the margin: doubtful */
        if (flip(m, x, y, t, k, &top) != 0)
            return -1;
    }
    return 0;
}

/* ---- the certificate ---------------------------------------------------------- */

/* A hull corner may also be exactly straight: three centres on one
 * axis-parallel line (exact placements do that). A computed difference
 * is 0 only when the coordinates are equal (Sterbenz), so the test is
 * exact; such a corner keeps its hull edges in the unique triangulation
 * (and gives its centres no budget). */
static int straight_corner(const double *x, const double *y, int a, int b, int c)
{
    return (x[b] - x[a] == 0.0 || y[c] - y[a] == 0.0) && (y[b] - y[a] == 0.0 || x[c] - x[a] == 0.0) &&
           (x[b] != x[a] || y[b] != y[a]) && (x[c] - x[b]) * (x[b] - x[a]) + (y[c] - y[b]) * (y[b] - y[a]) > 0.0;
}

enum { EVAL_OK = 0, EVAL_FAIL = -1, EVAL_MEND = 1 };

/* direction (dx, dy) at an angle in [pi, 2 pi); the signs of computed
 * differences are exact */
static int lower_half(double dx, double dy) { return dy < 0 || (dy == 0 && dx < 0); }

/* ---- the tests ------------------------------------------------------------
 * Keyed by where they live, so that a flip changes only its own: test t
 * (t < tri_cap) is triangle t's orientation; test tri_cap + 3t + k is
 * side k of triangle t when that triangle owns the side (its neighbour
 * across is none, the hull, or has a higher index): across an interior
 * side the in-circle test of the apex beyond, on a hull side the corner
 * at its end (convex, or exactly straight); on both, whether the side is
 * shorter than link_len. */
#define SIDE_ID(m, t, k) ((m)->tri_cap + 3 * (t) + (k))

static int owns_side(const DevMesh *m, int t, int k)
{
    int o = m->nb[3 * t + k];
    return o < 0 || o > t;
}

static int link_short(const DevMesh *m, const double *x, const double *y, int p, int q)
{
    double ex = x[q] - x[p], ey = y[q] - y[p];
    return ex * ex + ey * ey <= m->link_len * m->link_len;
}

/* The centres of side test (t, k): p -> q the side, a the triangle's third
 * centre, d the apex across (interior) or r the far end of the next hull
 * side (hull; *hull = 1). -1 when the hull cannot be walked. */
static int side_points(const DevMesh *m, int t, int k, int *a, int *p, int *q, int *d, int *hull)
{
    *a = m->tri[3 * t + k];
    *p = m->tri[3 * t + next3(k)];
    *q = m->tri[3 * t + prev3(k)];
    int o = m->nb[3 * t + k];
    if (o >= 0) {
        int j = side_facing(m, o, t);
        if (j < 0)
            return -1;
        *d = m->tri[3 * o + j];
        *hull = 0;
        return 0;
    }
    int ks, tn = hull_next(m, t, k, &ks);
    if (tn < 0)
        return -1;
    *d = m->tri[3 * tn + prev3(ks)];
    *hull = 1;
    return 0;
}

enum { WATCH_NONE, WATCH_TRI, WATCH_QUAD, WATCH_HULL, WATCH_BROKEN };

/* Watches test id, or refreshes what its slot remembers of it (the kind
 * and the centres, so that a step does not look them up again). */
static void watch(DevMesh *m, int id)
{
    int w = m->wslot[id];
    if (!m->watched[id]) {
        m->watched[id] = 1;
        w = m->wslot[id] = m->n_watch++;
        m->watch[w] = id;
    }
    int32_t *v = &m->wv[4 * w];
    m->wkind[w] = WATCH_NONE;
    if (id < m->tri_cap) {
        if (id < m->n_tri && m->tri[3 * id] >= 0) {
            memcpy(v, &m->tri[3 * id], 3 * sizeof *v);
            m->wkind[w] = WATCH_TRI;
        }
        return;
    }
    int sd = id - m->tri_cap, t = sd / 3, k = sd % 3, hull;
    if (t >= m->n_tri || m->tri[3 * t] < 0 || !owns_side(m, t, k))
        return; /* no test there now */
    if (side_points(m, t, k, &v[0], &v[1], &v[2], &v[3], &hull) != 0)
        m->wkind[w] = WATCH_BROKEN; /* the hull cannot be walked: a full check decides */
    else
        m->wkind[w] = hull ? WATCH_HULL : WATCH_QUAD;
}

/* The tests a changed triangle touches: its own, the sides its neighbours
 * own towards it, and on the hull the corner before its hull sides. */
static void watch_around(DevMesh *m, int t)
{
    if (t >= m->n_tri || m->tri[3 * t] < 0) {
        /* gone: what its slots remember is forgotten */
        for (int k = 0; k < 4; k++) {
            int id = k == 3 ? t : SIDE_ID(m, t, k);
            if (m->watched[id])
                watch(m, id);
        }
        return;
    }
    watch(m, t);
    for (int k = 0; k < 3; k++) {
        watch(m, SIDE_ID(m, t, k));
        int o = m->nb[3 * t + k];
        if (o >= 0) {
            int j = side_facing(m, o, t);
            if (j >= 0)
                watch(m, SIDE_ID(m, o, j));
        } else {
            int kp, tp = hull_prev(m, t, k, &kp);
            if (tp >= 0)
                watch(m, SIDE_ID(m, tp, kp));
        }
    }
}

/* Every test at (x, y): the triangles, then every owned side; the hull
 * must also turn once (a folded mesh can have only convex corners) and
 * the count of triangles be Euler's for n centres. EVAL_OK; EVAL_MEND:
 * sides that want a flip are pushed, a reflex hull corner sets *reflex;
 * EVAL_FAIL: a triangle is not positive (m->inverted says which) or a
 * test is doubtful. */
static int check_all(DevMesh *m, const double *x, const double *y, int *top, int *reflex)
{
    m->inverted = -1;
    for (int t = 0; t < m->n_tri; t++)
        if (m->tri[3 * t] >= 0 && !orient_ok(x, y, m->tri[3 * t], m->tri[3 * t + 1], m->tri[3 * t + 2])) {
            m->inverted = t;
            return EVAL_FAIL;
        }
    int mend = 0, wraps = 0, n_hull = 0;
    for (int t = 0; t < m->n_tri; t++) {
        if (m->tri[3 * t] < 0)
            continue;
        for (int k = 0; k < 3; k++) {
            if (!owns_side(m, t, k))
                continue;
            int a, p, q, d, hull;
            if (side_points(m, t, k, &a, &p, &q, &d, &hull) != 0)
                return EVAL_FAIL;
            if (hull) {
                n_hull++;
                if (!orient_ok(x, y, p, q, d) && !straight_corner(x, y, p, q, d)) {
                    *reflex = 1;
                    mend = 1;
                }
                wraps += lower_half(x[q] - x[p], y[q] - y[p]) && !lower_half(x[d] - x[q], y[d] - y[q]);
                continue;
            }
            double perm, l2, det = incircle(x, y, a, p, q, d, &perm, &l2);
            if (det < -CERT_MARGIN * perm)
                continue;
            if (!(det > CERT_MARGIN * perm) || push(m, top, t, k) != 0)
                return EVAL_FAIL;
            mend = 1;
        }
    }
    if (mend)
        return EVAL_MEND;
    if (wraps != 1 || m->n_live != 2 * m->n_vert - 2 - n_hull)
        return EVAL_FAIL;
    return EVAL_OK;
}

/* Test id is no longer watched: the last slot takes its place. */
static void unwatch(DevMesh *m, int id)
{
    int w = m->wslot[id], last = --m->n_watch;
    if (w != last) {
        int moved = m->watch[last];
        m->watch[w] = moved;
        m->wslot[moved] = w;
        memcpy(&m->wv[4 * w], &m->wv[4 * last], 4 * sizeof *m->wv);
        m->wkind[w] = m->wkind[last];
    }
    m->watched[id] = 0;
}

static inline int out_of_budget(const DevMesh *m, const double *x, const double *y, int v)
{
    double dx = x[v] - m->x0[v], dy = y[v] - m->y0[v];
    return dx * dx + dy * dy > m->budget2[v];
}

/* Centre v may move e2 (squared, shrunk) at most: its budget shrinks to
 * that, and v is queued to be budgeted again when it is beyond already. */
static inline void spend(DevMesh *m, const double *x, const double *y, int v, double e2)
{
    if (!(e2 < m->budget2[v]))
        return;
    m->budget2[v] = e2;
    if (!m->inq[v] && out_of_budget(m, x, y, v)) {
        int q = m->qhead + m->qlen++;
        m->queue[q < m->cap ? q : q - m->cap] = v;
        m->inq[v] = 1;
    }
}

/* Test id has squared slack e2 at its centres' references (a, b, c and d,
 * d < 0 for a triangle or a hull corner): watched when that is less than
 * watch_slack (near-degenerate quads, straight hull corners, sides near
 * the link length) or when it fails there; otherwise it bounds each of
 * their budgets. */
static inline void settle(DevMesh *m, const double *x, const double *y, int id, double e2, int a, int b,
                          int c, int d)
{
    if (!(e2 > 0.0) || e2 < m->watch_slack * m->watch_slack) {
        watch(m, id);
        return;
    }
    if (m->watched[id])
        unwatch(m, id);
    e2 *= BUDGET_SHRINK; /* the rounding of the slack and of the displacements */
    spend(m, x, y, a, e2);
    spend(m, x, y, b, e2);
    spend(m, x, y, c, e2);
    if (d >= 0)
        spend(m, x, y, d, e2);
}

/* settle() when every centre is at its reference (rereference): none can
 * be out of its budget, so the budgets only take the minimum (spend()
 * would queue no centre). */
static inline void settle_at_refs(DevMesh *m, int id, double e2, int a, int b, int c, int d)
{
    if (!(e2 > 0.0) || e2 < m->watch_slack * m->watch_slack) {
        watch(m, id);
        return;
    }
    if (m->watched[id])
        unwatch(m, id);
    e2 *= BUDGET_SHRINK;
    double *b2 = m->budget2;
    b2[a] = e2 < b2[a] ? e2 : b2[a];
    b2[b] = e2 < b2[b] ? e2 : b2[b];
    b2[c] = e2 < b2[c] ? e2 : b2[c];
    if (d >= 0)
        b2[d] = e2 < b2[d] ? e2 : b2[d];
}

/* A side's answer to "shorter than link_len?" at (x, y); *links is set
 * when it differs from the one last seen. */
static inline void see_link(DevMesh *m, const double *x, const double *y, int sd, int p, int q, int *links)
{
    uint8_t ls = (uint8_t)link_short(m, x, y, p, q);
    if (ls != m->lstat[sd]) {
        m->lstat[sd] = ls;
        *links = 1;
    }
}

/* The side test that side k of triangle t belongs to (its owner's). */
static int side_test(const DevMesh *m, int t, int k)
{
    int o = m->nb[3 * t + k];
    if (o < 0 || o > t)
        return SIDE_ID(m, t, k);
    int j = side_facing(m, o, t);
    return j < 0 ? -1 : SIDE_ID(m, o, j);
}

/* Budgets test id at its centres' references (once per epoch: a walk may
 * meet a test twice); a side's link answer is taken at (x, y). 0, or -1
 * when the hull cannot be walked. */
static int budget_test(DevMesh *m, const double *x, const double *y, int id, int *links)
{
    if (id < 0)
        return -1;
    if (m->stamp[id] == m->epoch)
        return 0;
    m->stamp[id] = m->epoch;
    const double *rx = m->x0, *ry = m->y0;
    if (id < m->tri_cap) {
        const int32_t *v = &m->tri[3 * id];
        settle(m, x, y, id, slack2_orient(rx, ry, v[0], v[1], v[2]), v[0], v[1], v[2], -1);
        return 0;
    }
    int sd = id - m->tri_cap, a, p, q, d, hull;
    if (side_points(m, sd / 3, sd % 3, &a, &p, &q, &d, &hull) != 0) {
        watch(m, id); /* WATCH_BROKEN: the next check gives up */
        return -1;
    }
    double e2 = with_link(rx, ry, p, q, m->link_len,
                          hull ? slack2_orient(rx, ry, p, q, d) : slack2_incircle(rx, ry, a, p, q, d));
    see_link(m, x, y, sd, p, q, links);
    settle(m, x, y, id, e2, p, q, d, hull ? -1 : a); /* a hull corner: p, q, r */
    return 0;
}

static void new_epoch(DevMesh *m)
{
    if (++m->epoch == 0) {
        memset(m->stamp, 0, (size_t)(4 * m->tri_cap) * sizeof *m->stamp);
        m->epoch = 1;
    }
}

/* Every centre's reference becomes (x, y) and every test of the certified
 * mesh is budgeted there (none watched before). */
static void rereference(DevMesh *m, const double *x, const double *y)
{
    const int n = m->n_vert;
    for (int i = 0; i < n; i++)
        m->budget2[i] = HUGE_VAL;
    m->n_watch = 0;
    memset(m->watched, 0, (size_t)(4 * m->tri_cap));
    memcpy(m->x0, x, (size_t)n * sizeof *x);
    memcpy(m->y0, y, (size_t)n * sizeof *y);
    memcpy(m->xp, x, (size_t)n * sizeof *x);
    memcpy(m->yp, y, (size_t)n * sizeof *y);
    new_epoch(m);
    int links = 0;
    const double lk = m->link_len;
    /* the triangles' and the owned interior sides' tests gathered in the
     * order of the loop below, their slacks taken together (two at a
     * time), then spent in that order */
    const int tc = m->tri_cap, sc = 3 * m->tri_cap;
    int32_t *ta = m->rq, *tb = ta + tc, *tcc = tb + tc;
    int32_t *qa = tcc + tc, *qp = qa + sc, *qq = qp + sc, *qd = qq + sc;
    double *ts = m->rv, *qs = ts + tc;
    int nt = 0, nq = 0;
    for (int t = 0; t < m->n_tri; t++) {
        const int32_t *v = &m->tri[3 * t];
        if (v[0] < 0)
            continue;
        ta[nt] = v[0];
        tb[nt] = v[1];
        tcc[nt++] = v[2];
        for (int k = 0; k < 3; k++) {
            int o = m->nb[3 * t + k], j;
            if (o < t || (j = side_facing(m, o, t)) < 0)
                continue; /* the hull, o's, or broken: below */
            qa[nq] = v[k];
            qp[nq] = v[next3(k)];
            qq[nq] = v[prev3(k)];
            qd[nq++] = m->tri[3 * o + j];
        }
    }
    slack2_orient_n(m, x, y, ta, tb, tcc, nt, ts);
    slack2_incircle_n(m, x, y, qa, qp, qq, qd, nq, qs);
    with_link_n(m, x, y, qp, qq, lk, nq, qs);
    for (int t = 0, it = 0, iq = 0; t < m->n_tri; t++) {
        const int32_t *v = &m->tri[3 * t];
        if (v[0] < 0)
            continue;
        settle_at_refs(m, t, ts[it++], v[0], v[1], v[2], -1);
        for (int k = 0; k < 3; k++) {
            int o = m->nb[3 * t + k];
            if (o < 0) {
                budget_test(m, x, y, SIDE_ID(m, t, k), &links); /* certified: cannot fail */
                continue;
            }
            if (o < t)
                continue; /* o's */
            if (side_facing(m, o, t) < 0) {
                watch(m, SIDE_ID(m, t, k)); /* WATCH_BROKEN: the next check gives up */
                continue;
            }
            int p = v[next3(k)], q = v[prev3(k)];
            m->lstat[3 * t + k] = (uint8_t)link_short(m, x, y, p, q);
            settle_at_refs(m, SIDE_ID(m, t, k), qs[iq], p, q, qd[iq], v[k]);
            iq++;
        }
    }
    m->budgets_valid = 1;
}

/* rebudget() of a centre on the hull: every test met walking around it
 * (budget_test tells the ones met twice), and the corner whose far end
 * it is. star_t[0..d-1]: its triangles from the one after the hull side
 * leaving it, counter-clockwise. */
static int rebudget_hull(DevMesh *m, const double *x, const double *y, int c, int *links)
{
    new_epoch(m);
    /* clockwise to the start of the fan (a hull side) */
    int t = m->vtri[c];
    for (int guard = 0;; guard++) {
        int j = index_in(&m->tri[3 * t], c);
        if (j < 0 || guard > m->n_tri)
            return -1;
        int o = m->nb[3 * t + prev3(j)];
        if (o < 0)
            break;
        t = o;
    }
    for (int guard = 0;; guard++) {
        int j = index_in(&m->tri[3 * t], c);
        if (j < 0 || guard > m->n_tri || budget_test(m, x, y, t, links) != 0)
            return -1;
        for (int k = 0; k < 3; k++)
            if (budget_test(m, x, y, side_test(m, t, k), links) != 0)
                return -1;
        int o = m->nb[3 * t + next3(j)]; /* counter-clockwise, across (w, c) */
        if (o < 0) {
            /* w -> c is a hull side: the corner before it ends at c */
            int kp, tp = hull_prev(m, t, next3(j), &kp);
            if (tp < 0)
                return -1;
            return budget_test(m, x, y, SIDE_ID(m, tp, kp), links);
        }
        t = o;
    }
}

/* Centre c left its budget: its reference becomes (rx0, ry0) and its
 * tests are budgeted again: the triangles around it and their sides (on
 * the hull also the corner whose far end it is). Inside, each triangle
 * (c, u, w) of its star (u, w its ring, counter-clockwise) holds three of
 * them: its orientation, the spoke c-u (the apex across is the ring's
 * previous centre) and the ring side u-w (its link answer does not
 * depend on c: budgeted, it keeps its part of the budgets). 0, or -1 when
 * the mesh cannot be walked around c. */
static int rebudget_at(DevMesh *m, const double *x, const double *y, int c, int *links, double rx0,
                       double ry0)
{
    m->x0[c] = rx0;
    m->y0[c] = ry0;
    m->budget2[c] = HUGE_VAL;
    m->n_rebudgets++;
    if (!m->vtri_ok)
        rebuild_vtri(m);
    int t0 = m->vtri[c], d = 0;
    if (t0 < 0)
        return -1;
    int32_t *st = m->star_t, *sj = m->star;
    for (int t = t0;;) {
        int j = index_in(&m->tri[3 * t], c);
        if (j < 0 || d >= m->cap)
            return -1;
        st[d] = t;
        sj[d++] = j;
        t = m->nb[3 * t + next3(j)]; /* counter-clockwise, across (w, c) */
        if (t < 0)
            return rebudget_hull(m, x, y, c, links);
        if (t == t0)
            break;
    }
    const double *rx = m->x0, *ry = m->y0, lk = m->link_len;
    /* the star's tests, gathered (triangle i = (c, u, w), the previous
     * ring centre up; the ring sides that are not on the hull with the
     * apex ao across), their slacks at the references taken together,
     * then spent in the order of the star */
    const int cs = m->cap + 1;
    int32_t *cc = m->sq, *su = cc + cs, *sw = su + cs, *sup = sw + cs, *sid = sup + cs;
    int32_t *gu = sid + cs, *gw = gu + cs, *gao = gw + cs, *gid = gao + cs;
    double *so = m->sv, *ss = so + cs, *sr = ss + cs;
    int tp = st[d - 1], jp = sj[d - 1], nr = 0;
    for (int i = 0; i < d; tp = st[i], jp = sj[i], i++) {
        int t = st[i], j = sj[i];
        const int32_t *v = &m->tri[3 * t];
        cc[i] = c;
        su[i] = v[next3(j)];
        sw[i] = v[prev3(j)];
        sup[i] = m->tri[3 * tp + next3(jp)];
        /* the spoke c -> u: side (j + 2) of t, (jp + 1) of tp */
        sid[i] = tp > t ? SIDE_ID(m, t, prev3(j)) : SIDE_ID(m, tp, next3(jp));
        /* the ring side u -> w: side j of t (on the hull its corner
         * test is not c's) */
        int o = m->nb[3 * t + j];
        if (o < 0)
            continue;
        int jo = side_facing(m, o, t);
        if (jo < 0)
            return -1;
        gu[nr] = su[i];
        gw[nr] = sw[i];
        gao[nr] = m->tri[3 * o + jo];
        gid[nr++] = o > t ? SIDE_ID(m, t, j) : SIDE_ID(m, o, jo);
    }
    slack2_orient_n(m, rx, ry, cc, su, sw, d, so);
    slack2_incircle_n(m, rx, ry, sw, cc, su, sup, d, ss);
    with_link_n(m, rx, ry, cc, su, lk, d, ss);
    slack2_incircle_n(m, rx, ry, cc, gu, gw, gao, nr, sr);
    for (int i = 0, k = 0; i < d; i++) {
        int t = st[i], u = su[i], w = sw[i];
        settle(m, x, y, t, so[i], c, u, w, -1);
        see_link(m, x, y, sid[i] - m->tri_cap, c, u, links);
        settle(m, x, y, sid[i], ss[i], w, c, u, sup[i]);
        if (m->nb[3 * t + sj[i]] < 0)
            continue; /* a hull side: not gathered */
        int id = gid[k];
        double e2 = sr[k];
        if (m->watched[id] && lk > 0) {
            e2 = with_link(rx, ry, u, w, lk, e2);
            see_link(m, x, y, id - m->tri_cap, u, w, links);
        }
        settle(m, x, y, id, e2, c, u, w, gao[k]);
        k++;
    }
    return 0;
}

/* Centre c left its budget. Its new reference is put ahead of it, along
 * the way it went since the last one (0.3 of that: most cells drift
 * for a while), so that it crosses its budget's disc rather than starting
 * from its centre; when the budget found there does not reach where c is
 * now, the reference is c's position. 0, or -1 (rebudget_at). */
static int rebudget(DevMesh *m, const double *x, const double *y, int c, int *links)
{
    double rx = x[c] + 0.3 * (x[c] - m->x0[c]), ry = y[c] + 0.3 * (y[c] - m->y0[c]);
    int r = rebudget_at(m, x, y, c, links, rx, ry);
    if (r != 0 || !out_of_budget(m, x, y, c))
        return r;
    m->n_rebudgets--;
    return rebudget_at(m, x, y, c, links, x[c], y[c]);
}

/* The watched tests at (x, y). EVAL_OK; EVAL_MEND: sides that want a flip
 * pushed, a reflex corner (*reflex), an inverted triangle (m->inverted);
 * EVAL_FAIL on a doubtful test. *links is set (and the side's status
 * updated) when a side crossed the link length. Tests of dead
 * triangles and sides no longer owned are dropped. */
static int check_watched(DevMesh *m, const double *x, const double *y, int *top, int *reflex, int *links)
{
    int mend = 0;
    m->inverted = -1;
    for (int w = 0; w < m->n_watch; w++) {
        const int32_t *v = &m->wv[4 * w];
        int kind = m->wkind[w], id = m->watch[w];
        if (kind == WATCH_TRI) {
            if (!orient_ok(x, y, v[0], v[1], v[2])) {
                m->inverted = id;
                mend = 1;
            }
            continue;
        }
        if (kind == WATCH_NONE) {
            unwatch(m, id); /* gone: the last slot comes here */
            w--;
            continue;
        }
        if (kind == WATCH_BROKEN)
            return EVAL_FAIL;
        int s = id - m->tri_cap, a = v[0], p = v[1], q = v[2], d = v[3];
        uint8_t ls = (uint8_t)link_short(m, x, y, p, q);
        if (ls != m->lstat[s]) {
            m->lstat[s] = ls;
            *links = 1;
        }
        if (kind == WATCH_HULL) {
            if (!orient_ok(x, y, p, q, d) && !straight_corner(x, y, p, q, d)) {
                *reflex = 1;
                mend = 1;
            }
            continue;
        }
        double perm, l2, det = incircle(x, y, a, p, q, d, &perm, &l2);
        if (det < -CERT_MARGIN * perm)
            continue;
        if (!(det > CERT_MARGIN * perm) || push(m, top, s / 3, s % 3) != 0)
            return EVAL_FAIL;
        mend = 1;
    }
    return mend ? EVAL_MEND : EVAL_OK;
}

/* A boundary centre that moved inside its neighbours' hull edge makes a
 * reflex hull corner u -> v -> w; the Delaunay triangulation then has the
 * triangle (u, w, v) (the hull goes straight from u to w). Glues such
 * ears (strictly positive, u-w not yet an edge, ears of one call sharing
 * no vertex) and pushes their inner sides. 1 if some ear was glued, 0 if
 * none could be, -1 when the mesh is not what it should be. */
static int glue_hull_ears(DevMesh *m, const double *x, const double *y, int *top)
{
    int t0 = -1, k0 = -1, n_hull = 0;
    for (int t = 0; t < m->n_tri && t0 < 0; t++)
        for (int k = 0; k < 3 && m->tri[3 * t] >= 0; k++)
            if (m->nb[3 * t + k] < 0) {
                t0 = t;
                k0 = k;
                break;
            }
    if (t0 < 0)
        return -1;
    /* the hull sides in order, into star_t (triangle) and star (side) */
    int t = t0, k = k0;
    do {
        if (n_hull >= m->cap)
            return -1;
        m->star_t[n_hull] = t;
        m->star[n_hull] = k;
        n_hull++;
        t = hull_next(m, t, k, &k);
        if (t < 0)
            return -1;
    } while (t != t0 || k != k0);
    if (n_hull <= 3)
        return 0;
    uint8_t *used = (uint8_t *)m->remap; /* scratch, n_vert bytes */
    memset(used, 0, (size_t)m->n_vert);
    int added = 0;
    for (int h = 0; h < n_hull; h++) {
        int t1 = m->star_t[h], k1 = m->star[h], t2 = m->star_t[(h + 1) % n_hull], k2 = m->star[(h + 1) % n_hull];
        int u = m->tri[3 * t1 + (k1 + 1) % 3], v = m->tri[3 * t1 + (k1 + 2) % 3];
        int w = m->tri[3 * t2 + (k2 + 2) % 3];
        if (orient_ok(x, y, u, v, w) || straight_corner(x, y, u, v, w))
            continue;
        if (used[u] || used[v] || used[w])
            continue; /* the next call */
        if (!orient_ok(x, y, u, w, v))
            return 0;
        /* u-w already an edge: turn around u */
        int tt = t1, linked = 0;
        for (int guard = 0; guard < m->n_tri + 2; guard++) {
            int j = index_in(&m->tri[3 * tt], u);
            if (m->tri[3 * tt + (j + 1) % 3] == w || m->tri[3 * tt + (j + 2) % 3] == w)
                linked = 1;
            int o = m->nb[3 * tt + (j + 1) % 3]; /* clockwise, from the side u -> v */
            if (o < 0 || linked)
                break;
            tt = o;
        }
        int T = linked ? -1 : new_tri(m);
        if (T < 0)
            return 0;
        set_tri(m, T, u, w, v, t2, t1, -1);
        edge_add(m, u, w);
        m->nb[3 * t2 + k2] = T;
        m->nb[3 * t1 + k1] = T;
        mark_dirty(m, t1);
        mark_dirty(m, t2);
        used[u] = used[v] = used[w] = 1;
        m->n_ears++;
        if (push(m, top, T, 0) || push(m, top, T, 1))
            return -1;
        added++;
    }
    return added > 0;
}

/* Sorted unique edges of the triangle list (a counting sort on the first
 * vertex, then insertion sort within its few entries). */
static void list_edges(DevMesh *m)
{
    int n = m->n_vert, np = 0;
    for (int i = 0; i <= n; i++)
        m->estart[i] = 0;
    for (int t = 0; t < m->n_tri; t++)
        for (int k = 0; k < 3 && m->tri[3 * t] >= 0; k++) {
            int o = m->nb[3 * t + k];
            if (o >= 0 && o < t)
                continue; /* each side once */
            int u = m->tri[3 * t + (k + 1) % 3], v = m->tri[3 * t + (k + 2) % 3];
            int a = u < v ? u : v, b = u < v ? v : u;
            m->pairs[2 * np] = a;
            m->pairs[2 * np + 1] = b;
            m->estart[a + 1]++;
            np++;
        }
    for (int i = 0; i < n; i++)
        m->estart[i + 1] += m->estart[i];
    int32_t *cur = m->cur;
    for (int i = 0; i < n; i++)
        cur[i] = m->estart[i];
    int32_t *row = m->rowb;
    for (int p = 0; p < np; p++)
        row[cur[m->pairs[2 * p]]++] = m->pairs[2 * p + 1];
    int out = 0;
    for (int a = 0; a < n; a++) {
        int lo = m->estart[a], hi = m->estart[a + 1];
        for (int i = lo + 1; i < hi; i++) /* insertion sort of the row */
            for (int j = i; j > lo && row[j - 1] > row[j]; j--) {
                int32_t t = row[j];
                row[j] = row[j - 1];
                row[j - 1] = t;
            }
        for (int i = lo; i < hi && out < m->edge_cap; i++) {
            m->ea[out] = a;
            m->eb[out] = row[i];
            out++;
        }
    }
    m->n_edges = out;
    m->edges_stale = 0;
}

static int unfold(DevMesh *m, const double *x, const double *y, int t);

static void untrack(DevMesh *m)
{
    m->tracked = 0;
    m->budgets_valid = 0;
}

/* One mend of what a check found: the folded triangle (a centre taken out
 * and in), the reflex hull corners (ears), the pushed sides (flips). 0, or
 * -1 when it cannot be mended here. */
static int mend(DevMesh *m, const double *x, const double *y, int top, int reflex)
{
    if (m->inverted >= 0)
        return unfold(m, x, y, m->inverted);
    if (reflex && glue_hull_ears(m, x, y, &top) <= 0)
        return -1;
    return lawson(m, x, y, top);
}

/* Checks the whole tracked mesh at (x, y) and mends it until the whole
 * certificate passes; lists the edges when they changed. 1, or 0
 * (untracked) when it cannot. */
static int certify(DevMesh *m, const double *x, const double *y)
{
    for (int round = 0; round < 12; round++) {
        int top = 0, reflex = 0;
        int r = check_all(m, x, y, &top, &reflex);
        if (r == EVAL_OK) {
            clear_dirty(m);
            if (m->edges_stale)
                list_edges(m);
            return 1;
        }
        if ((r == EVAL_FAIL && m->inverted < 0) || mend(m, x, y, top, reflex) != 0)
            break;
    }
    untrack(m);
    return 0;
}

int dev_mesh_certify(DevMesh *m, const double *x, const double *y, int n)
{
    if (!m->tracked || n != m->n_vert || n < 3 || m->n_live == 0) {
        untrack(m);
        return 0;
    }
    if (!certify(m, x, y))
        return 0;
    rereference(m, x, y);
    return 1;
}

/* The hull turns once and Euler's count holds (after a mend that may have
 * changed the hull): the parts of the certificate no single test holds. */
static int hull_winds_once(const DevMesh *m, const double *x, const double *y)
{
    int t0 = -1, k0 = -1;
    for (int t = 0; t < m->n_tri && t0 < 0; t++)
        for (int k = 0; k < 3 && t0 < 0; k++)
            if (m->tri[3 * t] >= 0 && m->nb[3 * t + k] < 0)
                t0 = t, k0 = k;
    if (t0 < 0)
        return 0;
    int t = t0, k = k0, n_hull = 0, wraps = 0;
    do {
        int p = m->tri[3 * t + next3(k)], q = m->tri[3 * t + prev3(k)];
        int ks, tn = hull_next(m, t, k, &ks);
        if (tn < 0 || ++n_hull > m->n_vert)
            return 0;
        int r = m->tri[3 * tn + prev3(ks)];
        wraps += lower_half(x[q] - x[p], y[q] - y[p]) && !lower_half(x[r] - x[q], y[r] - y[q]);
        t = tn;
        k = ks;
    } while (t != t0 || k != k0);
    return wraps == 1 && m->n_live == 2 * m->n_vert - 2 - n_hull;
}

/* The mesh is certified at (x, y): the positions an unfold takes a
 * centre back to. Returns r. */
static int settled(DevMesh *m, const double *x, const double *y, int r)
{
    memcpy(m->xp, x, (size_t)m->n_vert * sizeof *x);
    memcpy(m->yp, y, (size_t)m->n_vert * sizeof *y);
    return r;
}

#if DEV_MESH_AVX2
/* scan_budgets' first centres four at a time; *k found so far, returns
 * the first centre left */
AVX2 static int scan_budgets_avx2(const DevMesh *m, const double *x, const double *y, int n, int32_t *out, int *k)
{
    const double *x0 = m->x0, *y0 = m->y0, *b2 = m->budget2;
    int i = 0, kk = *k;
    for (; i + 4 <= n; i += 4) {
        __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(x + i), _mm256_loadu_pd(x0 + i));
        __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(y + i), _mm256_loadu_pd(y0 + i));
        __m256d d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        int mask = _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_loadu_pd(b2 + i), _CMP_GT_OQ));
        for (; mask; mask &= mask - 1)
            out[kk++] = i + __builtin_ctz((unsigned)mask);
    }
    *k = kk;
    return i;
}
#endif

/* The centres out of their budget (out_of_budget's test, the same IEEE
 * operations, four at a time with AVX2 or two with SSE2, as the slacks'
 * m->slack_path says), in index order into out; their
 * count. dev_mesh_follow takes them in that order and tests each again
 * when it comes to it: a centre in its budget here can leave it only by
 * a spend() (which queues it), and one out of it here can be budgeted
 * again before its turn, so the centres budgeted again and their order
 * are the one-by-one loop's. */
static int scan_budgets(const DevMesh *m, const double *x, const double *y, int n, int32_t *out)
{
    const double *x0 = m->x0, *y0 = m->y0, *b2 = m->budget2;
    int k = 0, i = 0;
#if DEV_MESH_AVX2
    if (m->slack_path == DEV_SLACKS_BEST && m->has_avx2)
        i = scan_budgets_avx2(m, x, y, n, out, &k);
#endif
#ifdef __SSE2__
    for (; i + 2 <= n && m->slack_path != DEV_SLACKS_SCALAR; i += 2) {
        __m128d dx = _mm_sub_pd(_mm_loadu_pd(x + i), _mm_loadu_pd(x0 + i));
        __m128d dy = _mm_sub_pd(_mm_loadu_pd(y + i), _mm_loadu_pd(y0 + i));
        __m128d d2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
        int mask = _mm_movemask_pd(_mm_cmpgt_pd(d2, _mm_loadu_pd(b2 + i)));
        if (mask) {
            out[k] = i;
            k += mask & 1;
            out[k] = i + 1;
            k += mask >> 1;
        }
    }
#endif
    for (; i < n; i++)
        if (out_of_budget(m, x, y, i))
            out[k++] = i;
    return k;
}

int dev_mesh_follow(DevMesh *m, const double *x, const double *y, int n)
{
    if (!m->tracked || n != m->n_vert)
        return -1;
    int links = 0;
    if (m->budgets_valid) {
        /* centres out of their budget are budgeted again where they are
         * now, and so are the neighbours that pushes out of theirs */
        int bad = 0, n_out = scan_budgets(m, x, y, n, m->outl);
        for (int k = 0; k < n_out && !bad; k++) {
            int i = m->outl[k];
            if (!out_of_budget(m, x, y, i))
                continue; /* budgeted again meanwhile (a neighbour's pushed it out) */
            bad = rebudget(m, x, y, i, &links) != 0;
            while (m->qlen > 0) {
                int v = m->queue[m->qhead];
                m->qhead = m->qhead + 1 < m->cap ? m->qhead + 1 : 0;
                m->qlen--;
                m->inq[v] = 0;
                if (!bad && out_of_budget(m, x, y, v))
                    bad = rebudget(m, x, y, v, &links) != 0;
            }
        }
        if (bad)
            m->budgets_valid = 0;
        int64_t flips = m->n_flips, unfolds = m->n_unfolds, ears = m->n_ears;
        /* while fewer tests are watched than about four fifths of all
         * (2.5 per triangle): past that a new reference is cheaper */
        for (int round = 0; round < 8 && !bad && m->n_watch <= 2 * m->n_live; round++) {
            int top = 0, reflex = 0;
            int r = check_watched(m, x, y, &top, &reflex, &links);
            if (r == EVAL_FAIL)
                break;
            if (r == EVAL_OK) {
                if (m->n_flips == flips && m->n_unfolds == unfolds && m->n_ears == ears)
                    return settled(m, x, y, links);
                /* mended here: the changed triangles' tests were watched
                 * and pass; what no single test holds is checked whole */
                if (!hull_winds_once(m, x, y))
                    break;
                if (m->edges_stale)
                    list_edges(m);
                return settled(m, x, y, 1);
            }
            clear_dirty(m);
            if (mend(m, x, y, top, reflex) != 0) {
                untrack(m);
                return -1;
            }
            for (int i = 0; i < m->n_dirty; i++)
                watch_around(m, m->dirty[i]);
            clear_dirty(m);
        }
    }
    /* many watched, no budgets, or a doubt: everything again, new budgets */
    m->n_follow_checks++;
    if (!certify(m, x, y))
        return -1;
    rereference(m, x, y);
    return 1;
}

int dev_mesh_holds(const DevMesh *m, const double *x, const double *y, int n)
{
    if (!m->tracked || n != m->n_vert)
        return 0;
    int top = 0, reflex = 0;
    /* check_all() writes only scratch (the flip stack, m->inverted) */
    return check_all((DevMesh *)m, x, y, &top, &reflex) == EVAL_OK;
}

/* The centres joined to c by an edge of the mesh into out (at most max,
 * each once); their count, -1 when the walk fails or they are more. */
static int ring_of(DevMesh *m, int c, int32_t *out, int max)
{
    if (!m->vtri_ok)
        rebuild_vtri(m);
    int t0 = m->vtri[c], k = 0;
    if (t0 < 0)
        return -1;
    for (int dir = 0; dir < 2; dir++) {
        /* counter-clockwise (across (w, c)), then clockwise (across (c,
         * u)) when the first way met the hull */
        for (int t = t0, guard = 0;; guard++) {
            int j = index_in(&m->tri[3 * t], c);
            if (j < 0 || guard > m->n_tri)
                return -1;
            int uw[2] = {m->tri[3 * t + next3(j)], m->tri[3 * t + prev3(j)]};
            for (int h = 0; h < 2; h++) {
                int i = 0;
                while (i < k && out[i] != uw[h])
                    i++;
                if (i == k) {
                    if (k >= max)
                        return -1;
                    out[k++] = uw[h];
                }
            }
            t = m->nb[3 * t + (dir == 0 ? next3(j) : prev3(j))];
            if (t < 0)
                break;
            if (t == t0)
                return k;
        }
    }
    return k;
}

int dev_mesh_common(DevMesh *m, int u, int v, int32_t *out, int max)
{
    int32_t ru[64], rv[64];
    if (!m->tracked || u < 0 || v < 0 || u >= m->n_vert || v >= m->n_vert)
        return -1;
    int nu = ring_of(m, u, ru, 64), nv = nu < 0 ? -1 : ring_of(m, v, rv, 64), k = 0;
    if (nv < 0)
        return -1;
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nv; j++)
            if (ru[i] == rv[j] && k < max)
                out[k++] = ru[i];
    return k;
}

/* ---- CGAL's triangulation and its adjacency ------------------------------ */

static int find_edge(const DevMesh *m, int u, int v)
{
    int a = u < v ? u : v, b = u < v ? v : u;
    for (int i = m->estart[a]; i < m->estart[a + 1]; i++)
        if (m->eb[i] == b)
            return i;
    return -1;
}

/* Triangle adjacency from CGAL's triangles and sorted edges; 0, or -1
 * when they are not a triangulated disc of all n centres. */
static int build_adjacency(DevMesh *m, int n)
{
    for (int i = 0; i <= n; i++)
        m->estart[i] = 0;
    for (int i = 0; i < m->n_edges; i++)
        m->estart[m->ea[i] + 1]++;
    for (int i = 0; i < n; i++)
        m->estart[i + 1] += m->estart[i];
    int32_t *first = m->pairs; /* per edge: the first side seen, -1, or -2 when full */
    for (int i = 0; i < m->n_edges; i++)
        first[i] = -1;
    int n_hull = 0;
    for (int t = 0; t < m->n_tri; t++)
        for (int k = 0; k < 3; k++) {
            int e = find_edge(m, m->tri[3 * t + (k + 1) % 3], m->tri[3 * t + (k + 2) % 3]);
            if (e < 0 || first[e] == -2)
                return -1;
            if (first[e] < 0) {
                first[e] = 3 * t + k;
                m->nb[3 * t + k] = -1;
            } else {
                m->nb[3 * t + k] = first[e] / 3;
                m->nb[first[e]] = t;
                first[e] = -2;
            }
        }
    for (int i = 0; i < m->n_edges; i++) {
        if (first[i] == -1)
            return -1; /* an edge of no triangle */
        n_hull += first[i] >= 0;
    }
    /* a disc with all n centres: Euler's count */
    if (m->n_tri != 2 * n - 2 - n_hull)
        return -1;
    m->n_vert = n;
    return 0;
}

int dev_mesh_triangulate(DevMesh *m, const double *x, const double *y, int n, Status *st)
{
    DtResult r;
    if (dt_triangulate(x, y, n, m->tri, m->tri_cap, m->ea, m->eb, m->edge_cap, &r, st) != 0)
        return -1;
    m->n_tri = r.n_tri;
    m->n_edges = r.n_edges;
    m->n_vert = n;
    m->edges_stale = 0;
    m->vtri_ok = 0;
    m->tracked = 0;
    if (r.n_dropped > 0 || n < 3 || r.n_tri == 0 || build_adjacency(m, n) != 0)
        return 0; /* collinear, duplicates: triangulated every step */
    m->tracked = 1;
    m->n_live = m->n_tri;
    m->n_free = 0;
    clear_dirty(m);
    int top = 0, reflex = 0;
    if (check_all(m, x, y, &top, &reflex) != EVAL_OK)
        untrack(m); /* doubtful: CGAL decides next step too */
    else
        rereference(m, x, y);
    return 0;
}

/* ---- births ------------------------------------------------------------- */

/* The visible hull sides from p, starting at hull side (t, k); into
 * star_t/star (triangle, side) in CCW hull order. Their count, or -1 on a
 * doubtful test. */
static int visible_chain(DevMesh *m, const double *x, const double *y, int p, int t, int k)
{
    int bt = t, bk = k, ft = t, fk = k, n = 1;
    /* backwards to the first visible side */
    for (;;) {
        int pk, pt = hull_prev(m, bt, bk, &pk);
        if (pt < 0)
            return -1;
        int u = m->tri[3 * pt + (pk + 1) % 3], v = m->tri[3 * pt + (pk + 2) % 3];
        if (orient_ok(x, y, v, u, p)) {
            if (pt == ft && pk == fk)
                return -1; /* the whole hull: cannot be */
            bt = pt;
            bk = pk;
            continue;
        }
        if (!orient_ok(x, y, u, v, p))
            return -1;
        break;
    }
    t = bt;
    k = bk;
    n = 0;
    for (;;) {
        if (n >= m->cap)
            return -1;
        m->star_t[n] = t;
        m->star[n] = k;
        n++;
        int nk, nt = hull_next(m, t, k, &nk);
        if (nt < 0)
            return -1;
        int u = m->tri[3 * nt + (nk + 1) % 3], v = m->tri[3 * nt + (nk + 2) % 3];
        if (orient_ok(x, y, v, u, p)) {
            if (nt == bt && nk == bk)
                return -1;
            t = nt;
            k = nk;
            continue;
        }
        if (!orient_ok(x, y, u, v, p))
            return -1;
        break;
    }
    return n;
}

/* Inserts centre p (not in the mesh) at (x[p], y[p]): the triangle it is
 * strictly inside is split in three, or it is joined to the hull sides it
 * sees; then Lawson's flips. 0, or -1 on a doubtful test (the mesh is
 * then not to be used). */
static int insert_vertex(DevMesh *m, const double *x, const double *y, int p)
{
    int t = 0, top = 0;
    while (t < m->n_tri && m->tri[3 * t] < 0)
        t++; /* the walk starts in a live triangle */
    if (t >= m->n_tri)
        return -1;
    /* the visibility walk (it ends in a Delaunay triangulation) */
    for (int guard = 0;; guard++) {
        if (guard > 4 * m->n_tri + 8) {
            return -1;
        }
        int cross = -1;
        for (int k = 0; k < 3 && cross < 0; k++) {
            int u = m->tri[3 * t + (k + 1) % 3], v = m->tri[3 * t + (k + 2) % 3];
            if (orient_ok(x, y, u, v, p))
                continue;
            if (!orient_ok(x, y, v, u, p)) {
                return -1;
            }
            cross = k;
        }
        if (cross < 0)
            break; /* strictly inside t */
        int o = m->nb[3 * t + cross];
        if (o >= 0) {
            t = o;
            continue;
        }
        /* outside the hull: a fan to every hull side p sees */
        int n = visible_chain(m, x, y, p, t, cross);
        if (n <= 0 || m->n_free + (m->tri_cap - m->n_tri) < n) {
            return -1;
        }
        int32_t *fan = m->remap; /* the fan's slots (free ones first: not consecutive) */
        for (int i = 0; i < n; i++)
            fan[i] = new_tri(m);
        for (int i = 0; i < n; i++) {
            int ht = m->star_t[i], hk = m->star[i];
            int u = m->tri[3 * ht + (hk + 1) % 3], v = m->tri[3 * ht + (hk + 2) % 3];
            int T = fan[i];
            /* (v, u, p): opposite v the side (u, p) -> the fan's previous
             * triangle, opposite u the side (p, v) -> the next, opposite p
             * the old hull side */
            set_tri(m, T, v, u, p, i > 0 ? fan[i - 1] : -1, i + 1 < n ? fan[i + 1] : -1, ht);
            m->nb[3 * ht + hk] = T;
            mark_dirty(m, ht);
            if (i == 0)
                edge_add(m, u, p);
            edge_add(m, v, p);
            if (push(m, &top, T, 2)) {
                return -1;
            }
        }
        return lawson(m, x, y, top);
    }
    if (m->n_free + (m->tri_cap - m->n_tri) < 2) {
        return -1;
    }
    int a = m->tri[3 * t], b = m->tri[3 * t + 1], c = m->tri[3 * t + 2];
    int n_bc = m->nb[3 * t], n_ca = m->nb[3 * t + 1], n_ab = m->nb[3 * t + 2];
    int t1 = new_tri(m), t2 = new_tri(m);
    set_tri(m, t, a, b, p, t1, t2, n_ab);
    set_tri(m, t1, b, c, p, t2, t, n_bc);
    set_tri(m, t2, c, a, p, t, t1, n_ca);
    replace_nb(m, n_bc, t, t1);
    replace_nb(m, n_ca, t, t2);
    edge_add(m, a, p);
    edge_add(m, b, p);
    edge_add(m, c, p);
    if (push(m, &top, t, 2) || push(m, &top, t1, 2) || push(m, &top, t2, 2))
        return -1;
    return lawson(m, x, y, top);
}

void dev_mesh_insert(DevMesh *m, const double *x, const double *y, int p)
{
    if (!m->tracked)
        return;
    if (p != m->n_vert || p >= m->cap || m->n_tri == 0) {
        untrack(m);
        return;
    }
    m->n_vert++;
    if (insert_vertex(m, x, y, p) != 0)
        untrack(m);
}

/* ---- deaths --------------------------------------------------------------- */

/* Removes vertex v: its star, CCW, into star (link vertices) and star_t
 * (the triangle (v, star[i], star[i+1])); ears of the link (convex, their
 * circle free of the other link vertices) are flipped off until the star
 * is a triangle (inside) or has no ear left (on the hull), then the
 * remaining triangles go: replaced by one (inside) or dropped (the hull
 * then runs along the link). 0, or -1 when it cannot be done here. */
static int remove_vertex(DevMesh *m, const double *x, const double *y, int v, int *top)
{
    int t0 = m->vtri[v];
    if (t0 < 0)
        return -1;
    /* turn clockwise to the start of the fan (a hull side) or all round */
    int t = t0, hull = 0;
    for (int guard = 0;; guard++) {
        if (guard > m->cap)
            return -1;
        int j = index_in(&m->tri[3 * t], v);
        int o = m->nb[3 * t + (j + 2) % 3];
        if (o < 0) {
            hull = 1;
            break;
        }
        if (o == t0)
            break;
        t = o;
    }
    int d = 0;
    int32_t *u = m->star, *st = m->star_t;
    for (int s = t;;) {
        if (d + 1 >= m->cap)
            return -1;
        int j = index_in(&m->tri[3 * s], v);
        st[d] = s;
        u[d] = m->tri[3 * s + (j + 1) % 3];
        d++;
        int o = m->nb[3 * s + (j + 1) % 3];
        if (o < 0) {
            u[d] = m->tri[3 * s + (j + 2) % 3]; /* the chain's last vertex */
            break;
        }
        if (o == t)
            break;
        s = o;
    }
    /* interior: u[0..d-1] cyclic, st[i] = (v, u[i], u[i+1 mod d]);
     * hull: u[0..d], st[i] = (v, u[i], u[i+1]) */
    for (;;) {
        int nu = hull ? d + 1 : d;
        if (!hull && d <= 3)
            break;
        int ear = -1;
        for (int i = hull ? 1 : 0; i < d && ear < 0; i++) {
            int ip = (i + nu - 1) % nu, in = (i + 1) % nu;
            int a = u[ip], b = u[i], c = u[in];
            if (!orient_ok(x, y, a, b, c) || !orient_ok(x, y, v, a, c))
                continue;
            int empty = 1;
            for (int w = 0; w < nu && empty; w++)
                if (w != ip && w != i && w != in && !outside_ok(x, y, a, b, c, u[w]))
                    empty = 0;
            if (empty)
                ear = i;
        }
        if (ear < 0) {
            if (hull)
                break;
            return -1;
        }
        if (!hull && ear == 0) {
            /* turn the cycle so that the ear is last (no wrap below) */
            int u0 = u[0], s0 = st[0];
            for (int i = 0; i + 1 < d; i++) {
                u[i] = u[i + 1];
                st[i] = st[i + 1];
            }
            u[d - 1] = u0;
            st[d - 1] = s0;
            ear = d - 1;
        }
        int ip = (ear + nu - 1) % nu;
        int T = st[ip]; /* (v, u[ip], u[ear]) */
        int k = index_in(&m->tri[3 * T], u[ip]);
        if (flip(m, x, y, T, k, top) != 0)
            return -1;
        /* T is the ear now, st[ear] is (v, u[ip], u[ear+1]) */
        for (int i = ear; i + 1 < nu; i++)
            u[i] = u[i + 1];
        for (int i = ip; i + 1 < d; i++)
            st[i] = st[i + 1];
        d--;
        if (hull && d == 0)
            return -1;
    }
    if (!hull) {
        int T0 = st[0], T1 = st[1], T2 = st[2];
        int n01 = m->nb[3 * T0 + index_in(&m->tri[3 * T0], v)];
        int n12 = m->nb[3 * T1 + index_in(&m->tri[3 * T1], v)];
        int n20 = m->nb[3 * T2 + index_in(&m->tri[3 * T2], v)];
        if (!orient_ok(x, y, u[0], u[1], u[2]))
            return -1;
        set_tri(m, T0, u[0], u[1], u[2], n12, n20, n01);
        replace_nb(m, n12, T1, T0);
        replace_nb(m, n20, T2, T0);
        kill_tri(m, T1);
        kill_tri(m, T2);
        for (int i = 0; i < 3; i++)
            edge_remove(m, v, u[i]);
        if (push(m, top, T0, 0) || push(m, top, T0, 1) || push(m, top, T0, 2))
            return -1;
    } else {
        for (int i = 0; i < d; i++) {
            int T = st[i];
            int o = m->nb[3 * T + index_in(&m->tri[3 * T], v)];
            if (o < 0)
                return -1; /* the mesh would fall apart */
            replace_nb(m, o, T, -1);
            kill_tri(m, T);
        }
        for (int i = 0; i <= d; i++)
            edge_remove(m, v, u[i]);
    }
    return 0;
}

/* Drops the dead triangles (tri[3t] < 0), keeping the order of the
 * others, and renumbers the sides that point to them. */
static void compact_triangles(DevMesh *m)
{
    int32_t *map = m->stack; /* n_tri entries */
    int k = 0;
    for (int t = 0; t < m->n_tri; t++)
        map[t] = m->tri[3 * t] >= 0 ? k++ : -1;
    for (int t = 0; t < m->n_tri; t++) {
        if (map[t] < 0)
            continue;
        for (int s = 0; s < 3; s++) {
            int o = m->nb[3 * t + s];
            m->tri[3 * map[t] + s] = m->tri[3 * t + s];
            m->nb[3 * map[t] + s] = o >= 0 ? map[o] : -1;
        }
    }
    m->n_tri = m->n_live = k;
    m->n_free = 0;
    m->vtri_ok = 0;
}

/* A centre that moved across a side of its star folds the mesh (triangle
 * t is no longer positive): of t's centres, the one that moved most since
 * the mesh was last certified (xp, yp) is taken out with its position
 * then, and inserted at its new one. 0, or -1 when that cannot be
 * done here (CGAL then). */
static int unfold(DevMesh *m, const double *x, const double *y, int t)
{
    const int n = m->n_vert;
    int v = -1;
    double most = -1.0;
    for (int k = 0; k < 3; k++) {
        int c = m->tri[3 * t + k];
        double dx = x[c] - m->xp[c], dy = y[c] - m->yp[c], d2 = dx * dx + dy * dy;
        if (d2 > most) {
            most = d2;
            v = c;
        }
    }
    double *xs = m->tslack, *ys = m->tslack + m->cap;
    memcpy(xs, x, (size_t)n * sizeof *x);
    memcpy(ys, y, (size_t)n * sizeof *y);
    xs[v] = m->xp[v];
    ys[v] = m->yp[v];
    rebuild_vtri(m);
    int top = 0;
    if (n <= 4 || remove_vertex(m, xs, ys, v, &top) != 0 || lawson(m, xs, ys, top) != 0)
        return -1;
    m->n_unfolds++;
    return insert_vertex(m, x, y, v);
}

void dev_mesh_remove(DevMesh *m, const double *x, const double *y, int n, const uint8_t *drop)
{
    if (!m->tracked)
        return;
    if (n != m->n_vert) {
        untrack(m);
        return;
    }
    int left = 0;
    for (int i = 0; i < n; i++)
        left += !drop[i];
    if (left < 3) {
        untrack(m);
        return;
    }
    for (int v = 0; v < n; v++) {
        if (!drop[v])
            continue;
        rebuild_vtri(m);
        int top = 0;
        if (remove_vertex(m, x, y, v, &top) != 0 || lawson(m, x, y, top) != 0) {
            untrack(m);
            return;
        }
    }
    compact_triangles(m);
    int k = 0;
    for (int i = 0; i < n; i++)
        m->remap[i] = drop[i] ? -1 : k++;
    for (int i = 0; i < 3 * m->n_tri; i++) {
        int r = m->remap[m->tri[i]];
        if (r < 0) {
            untrack(m);
            return;
        }
        m->tri[i] = r;
    }
    /* the removals took their edges out of the list; the renumbering
     * keeps the order */
    for (int i = 0; i < m->n_edges && !m->edges_stale; i++) {
        int a = m->remap[m->ea[i]], b = m->remap[m->eb[i]];
        if (a < 0 || b < 0)
            m->edges_stale = 1;
        m->ea[i] = a;
        m->eb[i] = b;
    }
    m->n_vert = k;
}

/* ---- life of the mesh --------------------------------------------------- */

int dev_mesh_init(DevMesh *m, int cap, Status *st)
{
    memset(m, 0, sizeof *m);
#if DEV_MESH_AVX2
    __builtin_cpu_init();
    m->has_avx2 = __builtin_cpu_supports("avx2") != 0;
#endif
    m->cap = cap;
    m->edge_cap = 3 * cap + 3;
    m->tri_cap = 2 * cap + 1;
    size_t c = (size_t)cap, ec = (size_t)m->edge_cap, tc = (size_t)m->tri_cap;
    size_t nt = 4 * tc; /* test ids: a triangle's, then its three sides' */
    struct {
        void **p;
        size_t n, size;
    } arrays[] = {
        {(void **)&m->tri, 3 * tc, sizeof(int32_t)},      {(void **)&m->nb, 3 * tc, sizeof(int32_t)},
        {(void **)&m->ea, ec, sizeof(int32_t)},           {(void **)&m->eb, ec, sizeof(int32_t)},
        {(void **)&m->x0, c, sizeof(double)},             {(void **)&m->y0, c, sizeof(double)},
        {(void **)&m->budget2, c, sizeof(double)},        {(void **)&m->stack, 6 * tc + 8, sizeof(int32_t)},
        {(void **)&m->vtri, c, sizeof(int32_t)},          {(void **)&m->star, c + 1, sizeof(int32_t)},
        {(void **)&m->star_t, c + 1, sizeof(int32_t)},    {(void **)&m->remap, c + 8, sizeof(int32_t)},
        {(void **)&m->estart, c + 1, sizeof(int32_t)},    {(void **)&m->pairs, 3 * tc * 2, sizeof(int32_t)},
        {(void **)&m->rowb, 3 * tc, sizeof(int32_t)},     {(void **)&m->cur, c + 1, sizeof(int32_t)},
        {(void **)&m->watched, nt, 1},                    {(void **)&m->watch, nt, sizeof(int32_t)},
        {(void **)&m->xp, c, sizeof(double)},             {(void **)&m->yp, c, sizeof(double)},
        {(void **)&m->lstat, 3 * tc, 1},                  {(void **)&m->tslack, nt, sizeof(double)},
        {(void **)&m->freet, tc, sizeof(int32_t)},        {(void **)&m->dirty, tc, sizeof(int32_t)},
        {(void **)&m->isdirty, tc, 1},                    {(void **)&m->wslot, nt, sizeof(int32_t)},
        {(void **)&m->wv, 4 * nt, sizeof(int32_t)},       {(void **)&m->wkind, nt, 1},
        {(void **)&m->stamp, nt, sizeof(uint32_t)},       {(void **)&m->queue, c, sizeof(int32_t)},
        {(void **)&m->inq, c, 1},                         {(void **)&m->outl, c, sizeof(int32_t)},
        {(void **)&m->sq, 9 * (c + 1), sizeof(int32_t)},   {(void **)&m->sv, 4 * (c + 1), sizeof(double)},
        {(void **)&m->rq, 15 * tc, sizeof(int32_t)},       {(void **)&m->rv, 7 * tc, sizeof(double)},
    };
    for (size_t i = 0; i < sizeof arrays / sizeof arrays[0]; i++) {
        *arrays[i].p = calloc(arrays[i].n ? arrays[i].n : 1, arrays[i].size);
        if (!*arrays[i].p) {
            dev_mesh_free(m);
            st_fail(st, ST_NOMEM, "dev_mesh_init: out of memory for %d cells", cap);
            return -1;
        }
    }
    return 0;
}

void dev_mesh_free(DevMesh *m)
{
    void *arrays[] = {m->rq, m->rv, m->sq, m->sv, m->outl, m->tri,   m->nb,     m->ea,   m->eb,     m->x0,    m->y0,
                      m->budget2, m->stack, m->vtri, m->star,  m->star_t, m->remap,
                      m->estart, m->pairs,  m->rowb, m->cur,
                      m->watched, m->watch, m->xp, m->yp, m->lstat, m->tslack,
                      m->freet,  m->dirty,  m->isdirty, m->wslot, m->wv,  m->wkind,
                      m->stamp, m->queue, m->inq};
    for (size_t i = 0; i < sizeof arrays / sizeof arrays[0]; i++)
        free(arrays[i]);
    memset(m, 0, sizeof *m);
}

void dev_mesh_clear(DevMesh *m)
{
    m->n_tri = m->n_edges = m->n_vert = m->n_live = m->n_free = 0;
    m->tracked = 0;
    m->edges_stale = 0;
    m->budgets_valid = 0;
    m->vtri_ok = 0;
}
