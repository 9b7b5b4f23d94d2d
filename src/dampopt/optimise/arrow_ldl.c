/* A symmetric indefinite solver for IPOPT's KKT systems of small, dense-
 * column NLPs, behind the HSL MA27 interface that IPOPT loads at run time
 * (options linear_solver=ma27, hsllib=<this library>).
 *
 * The interface. IPOPT's Ma27TSolverInterface (IpMa27TSolverInterface.cpp)
 * loads four symbols from hsllib by name (its LibraryLoader appends the
 * Fortran name mangling of its build: a trailing underscore here) and calls
 * them with every argument by pointer, Fortran style: ints are IPOPT's
 * ipindex (32-bit; an IPOPT built with 64-bit indices is not supported) and
 * reals its ipnumber (double; IPOPT_SINGLE is not supported), indices 1-based.
 * Implemented, with HSL MA27's argument lists:
 *   ma27id_(ICNTL[30], CNTL[5])        defaults; CNTL(1) = u = 0.1 (IPOPT then
 *                                       sets CNTL(1) = ma27_pivtol before each ma27bd_)
 *   ma27ad_(N, NZ, IRN, ICN, IW, LIW, IKEEP[3N], IW1[2N], NSTEPS, IFLAG, ICNTL, CNTL, INFO[20], OPS)
 *       analysis: the partition into IKEEP; INFO(5), INFO(6): LA and LIW needed
 *       (IPOPT allocates ma27_la_init_factor and ma27_liw_init_factor times these)
 *   ma27bd_(N, NZ, IRN, ICN, A, LA, IW, LIW, IKEEP, NSTEPS, MAXFRT, IW1[2N], ICNTL, CNTL, INFO[20])
 *       factorization of the NZ entries in A (duplicates summed; any of the
 *       two triangles); INFO(1) = 0, or 3 (singular: INFO(2) = the rank;
 *       IPOPT then perturbs), -3 / -4 (LIW / LA too small: INFO(2) = the
 *       size needed; IPOPT enlarges, refills A and calls again), -1 (an index
 *       out of range or a non-finite value); INFO(15) = negative eigenvalues,
 *       the inertia IPOPT's correction needs; MAXFRT = the length of W for ma27cd_
 *   ma27cd_(N, A, LA, IW, LIW, W[MAXFRT], MAXFRT, RHS, IW1[NSTEPS], NSTEPS, ICNTL, last)
 *       one solve in place in RHS. HSL's last argument is INFO; IPOPT 3.14.0
 *       to 3.14.13 passed its CNTL[5] there instead (fixed in 3.14.14, IPOPT
 *       issue 738), so ma27cd_ never writes it: 20 ints written into 5
 *       doubles overwrote the fields after IPOPT's cntl_ (its iw_, ikeep_
 *       pointers), which crashed IPOPT 3.14.11 (CasADi 3.6) mid-multistart.
 * ICNTL and IFLAG are ignored (no printing, no user pivot order); all the
 * state lives in IKEEP, IW and A, as with MA27. Nothing else of MA27 is
 * here (IPOPT calls only these four).
 * Tested against IPOPT 3.14.11 (CasADi 3.6.7, CNTL last) and 3.14.19
 * (CasADi 3.8.2, INFO last): dampopt.optimise.kkt.TESTED_IPOPT, which
 * tests/test_kkt.py checks the loaded IPOPT against. The argument lists
 * were read in IpMa27TSolverInterface.{hpp,cpp} of IPOPT 3.14.0 to 3.14.15
 * (the same but for MA27C's last argument). For another IPOPT version:
 * re-read its IpMa27TSolverInterface, then extend TESTED_IPOPT and this list.
 *
 * Why: dampopt's NLPs have a handful of variables and one row per frequency,
 * so IPOPT's augmented system is an "arrowhead": every constraint's
 * multiplier y_i and slack s_i couple only to each other and to the few
 * variables. MUMPS took about a third of a Model A multistart (perf) for a
 * system whose arithmetic is about 10 k flops.
 *
 * How: the high-degree nodes (the variables) form a dense set D; removing
 * them splits the graph into small connected components (here {s_i, y_i}).
 * Each component block A_cc is factorized densely (Bunch-Kaufman LDL^T),
 * F_c = A_cc^-1 A_cD is formed, and the Schur complement
 * S = A_DD - sum_c A_Dc F_c is factorized densely too. The inertia is the sum
 * of the blocks' inertias (Haynsworth), which IPOPT's inertia correction
 * needs. A component whose block is singular, or whose elimination would
 * grow entries beyond 1/u (|F_c| > 1/CNTL(1), MA27's pivot threshold u), is
 * not eliminated first but delayed into S with its coupling to D, as a
 * sparse solver delays a pivot: an equality multiplier's zero diagonal is
 * then pivoted together with the variables. Where the component's nodes
 * without coupling to D can be eliminated stably on their own, they are,
 * and only the coupled rest is delayed (a strongly active row, slack term
 * ~1e10: the slack is eliminated, its multiplier delayed), as MA27 would
 * pivot them. Any structure works; one without small components ends up
 * dense (sized for a few hundred dense nodes, not thousands).
 *
 * State lives only in the caller's arrays, as with MA27: IKEEP (3N ints) holds
 * the partition from the analysis (ma27ad); IW and A (after the matrix
 * values) hold the factors for the solves (ma27cd).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* the four entry points are this library's only exported symbols */
#ifdef _WIN32
#define MA27_EXPORT __declspec(dllexport)
#else
#define MA27_EXPORT
#endif

/* bk_solve inlined at each call, so that a one-column solve's loops over
 * the columns (m = 1, ld = 1) compile away */
#if defined(__GNUC__) || defined(__clang__)
#define INLINE inline __attribute__((always_inline))
#elif defined(_MSC_VER)
#define INLINE __forceinline
#else
#define INLINE inline
#endif

#define COMPONENT_MAX 32 /* a larger component moves its highest-degree nodes to D */
#define DENSE_MAX 400    /* beyond this many dense nodes, factorize all of A densely */
#define HEADER 5         /* IW: n, components, dense nodes, first factor entry in A, order of S */

static const double BK_ALPHA = 0.6403882032022076; /* (1 + sqrt(17)) / 8 */

/* ---- dense Bunch-Kaufman LDL^T, full storage, row-major, lower triangle used ---- */

/* Factorize the k x k symmetric matrix a in place (L below the diagonal, D on it
 * and in the 2x2 blocks' sub-diagonal); ipiv as LAPACK's dsytf2 (0-based; a 2x2
 * pivot is stored as -(p+1) in both of its rows). Counts negative and zero
 * eigenvalues of D; a pivot is zero only when exactly zero, as MA27's default
 * (a relative threshold flags the well-defined small pivots of a Schur
 * complement with barrier terms of 1e10 as singular). */
static void bk_factor(double *a, int k, int *ipiv, int *neg, int *zero)
{
#define A(i, j) a[(size_t)(i) * k + (j)]
    int j = 0;
    while (j < k) {
        int step = 1, p = j;
        double ajj = fabs(A(j, j)), colmax = 0.0;
        int imax = j;
        for (int i = j + 1; i < k; i++)
            if (fabs(A(i, j)) > colmax) { colmax = fabs(A(i, j)); imax = i; }
        if (fmax(ajj, colmax) == 0.0) { /* a zero column: a zero pivot */
            ipiv[j] = j;
            A(j, j) = 0.0;
            (*zero)++;
            j++;
            continue;
        }
        if (ajj < BK_ALPHA * colmax) {
            double rowmax = 0.0;
            for (int c = j; c < imax; c++) rowmax = fmax(rowmax, fabs(A(imax, c)));
            for (int r = imax + 1; r < k; r++) rowmax = fmax(rowmax, fabs(A(r, imax)));
            if (ajj * rowmax >= BK_ALPHA * colmax * colmax) p = j;
            else if (fabs(A(imax, imax)) >= BK_ALPHA * rowmax) p = imax;
            else { p = imax; step = 2; }
        }
        int kk = j + step - 1; /* the row that p is swapped into */
        if (p != kk) {         /* symmetric interchange of kk and p in the trailing lower triangle */
            for (int r = p + 1; r < k; r++) { double t = A(r, kk); A(r, kk) = A(r, p); A(r, p) = t; }
            for (int c = kk + 1; c < p; c++) { double t = A(c, kk); A(c, kk) = A(p, c); A(p, c) = t; }
            double t = A(kk, kk); A(kk, kk) = A(p, p); A(p, p) = t;
            if (step == 2) { t = A(kk, j); A(kk, j) = A(p, j); A(p, j) = t; }
        }
        if (step == 1) {
            double d = A(j, j);
            if (d == 0.0) { (*zero)++; ipiv[j] = p; j++; continue; }
            if (d < 0) (*neg)++;
            for (int r = j + 1; r < k; r++) {
                double l = A(r, j) / d;
                for (int c = j + 1; c <= r; c++) A(r, c) -= l * A(c, j);
                /* A(c, j) for c < r is still the unscaled column here: scale after the row loop */
            }
            for (int r = j + 1; r < k; r++) A(r, j) /= d;
            ipiv[j] = p;
        } else {
            double d11 = A(j, j), d21 = A(j + 1, j), d22 = A(j + 1, j + 1);
            double det = d11 * d22 - d21 * d21;
            if (det < 0) (*neg)++;
            else if (d11 + d22 < 0) (*neg) += 2;
            if (det == 0.0) (*zero)++;
            for (int r = j + 2; r < k; r++) {
                /* [l1 l2] = [a_r,j a_r,j+1] D^-1 */
                double x1 = A(r, j), x2 = A(r, j + 1);
                double l1 = (d22 * x1 - d21 * x2) / det, l2 = (d11 * x2 - d21 * x1) / det;
                for (int c = j + 2; c <= r; c++) A(r, c) -= l1 * A(c, j) + l2 * A(c, j + 1);
            }
            for (int r = j + 2; r < k; r++) {
                double x1 = A(r, j), x2 = A(r, j + 1);
                A(r, j) = (d22 * x1 - d21 * x2) / det;
                A(r, j + 1) = (d11 * x2 - d21 * x1) / det;
            }
            ipiv[j] = ipiv[j + 1] = -(p + 1);
        }
        j += step;
    }
#undef A
}

/* Solve (P L D L^T P^T) X = B in place for the m columns of B, row r of
 * which starts at b + r * ld (one right-hand side: m = 1, ld = 1). Each
 * column meets the same operations in the same order whatever m is, so a
 * column solved among others is bit for bit the column solved alone; the
 * loops over the columns are innermost, so that a component's coupling to
 * the nd dense nodes (F_c = A_cc^-1 A_cD) is one call, not nd. */
static INLINE void bk_solve(const double *a, int k, const int *ipiv, double *b, int m, int ld)
{
#define A(i, j) a[(size_t)(i) * k + (j)]
#define X(i, c) b[(size_t)(i) * ld + (c)]
    /* forward: apply the interchanges and L, in factorization order */
    for (int j = 0; j < k;) {
        if (ipiv[j] >= 0) {
            int p = ipiv[j];
            if (p != j)
                for (int c = 0; c < m; c++) { double t = X(j, c); X(j, c) = X(p, c); X(p, c) = t; }
            for (int r = j + 1; r < k; r++) {
                double l = A(r, j);
                for (int c = 0; c < m; c++) X(r, c) -= l * X(j, c);
            }
            j++;
        } else {
            int p = -ipiv[j] - 1;
            if (p != j + 1)
                for (int c = 0; c < m; c++) { double t = X(j + 1, c); X(j + 1, c) = X(p, c); X(p, c) = t; }
            for (int r = j + 2; r < k; r++) {
                double l1 = A(r, j), l2 = A(r, j + 1);
                for (int c = 0; c < m; c++) X(r, c) -= l1 * X(j, c) + l2 * X(j + 1, c);
            }
            j += 2;
        }
    }
    /* D */
    for (int j = 0; j < k;) {
        if (ipiv[j] >= 0) {
            double d = A(j, j);
            for (int c = 0; c < m; c++) X(j, c) = d != 0.0 ? X(j, c) / d : 0.0;
            j++;
        } else {
            double d11 = A(j, j), d21 = A(j + 1, j), d22 = A(j + 1, j + 1), det = d11 * d22 - d21 * d21;
            for (int c = 0; c < m; c++) {
                double x1 = X(j, c), x2 = X(j + 1, c);
                X(j, c) = (d22 * x1 - d21 * x2) / det;
                X(j + 1, c) = (d11 * x2 - d21 * x1) / det;
            }
            j += 2;
        }
    }
    /* backward: L^T and the interchanges in reverse order */
    for (int j = k - 1; j >= 0;) {
        if (ipiv[j] >= 0) {
            for (int r = j + 1; r < k; r++) {
                double l = A(r, j);
                for (int c = 0; c < m; c++) X(j, c) -= l * X(r, c);
            }
            int p = ipiv[j];
            if (p != j)
                for (int c = 0; c < m; c++) { double t = X(j, c); X(j, c) = X(p, c); X(p, c) = t; }
            j--;
        } else { /* rows j-1, j form the block */
            int j0 = j - 1;
            for (int r = j + 1; r < k; r++) {
                double l0 = A(r, j0), l1 = A(r, j);
                for (int c = 0; c < m; c++) {
                    X(j0, c) -= l0 * X(r, c);
                    X(j, c) -= l1 * X(r, c);
                }
            }
            int p = -ipiv[j] - 1;
            if (p != j)
                for (int c = 0; c < m; c++) { double t = X(j, c); X(j, c) = X(p, c); X(p, c) = t; }
            j -= 2;
        }
    }
#undef X
#undef A
}

/* ---- the partition (analysis) ---- */

static int uf_find(int *parent, int i)
{
    while (parent[i] != i) { parent[i] = parent[parent[i]]; i = parent[i]; }
    return i;
}

/* comp[i]: component of node i (0..nc-1) or -1 for a dense node; local[i]: its
 * index in its component or in D. Returns nc; *nd gets |D|. */
static int partition(int n, int nz, const int *irn, const int *icn, int *comp, int *local, int *nd_out)
{
    int *degree = calloc((size_t)n, sizeof(int)), *parent = malloc((size_t)n * sizeof(int));
    int *size = malloc((size_t)n * sizeof(int));
    int nd = 0, nc = 0;
    for (int e = 0; e < nz; e++)
        if (irn[e] != icn[e]) { degree[irn[e] - 1]++; degree[icn[e] - 1]++; }
    for (int i = 0; i < n; i++) comp[i] = 0; /* 0: sparse, -1: dense */
    for (;;) {
        for (int i = 0; i < n; i++) { parent[i] = i; size[i] = 0; }
        for (int e = 0; e < nz; e++) {
            int i = irn[e] - 1, j = icn[e] - 1;
            if (i == j || comp[i] < 0 || comp[j] < 0) continue;
            int ri = uf_find(parent, i), rj = uf_find(parent, j);
            if (ri != rj) parent[ri] = rj;
        }
        int biggest = 0;
        for (int i = 0; i < n; i++)
            if (comp[i] >= 0) { int r = uf_find(parent, i); if (++size[r] > biggest) biggest = size[r]; }
        if (biggest <= COMPONENT_MAX) break;
        /* move the highest-degree nodes of oversized components to D */
        int top = 0;
        for (int i = 0; i < n; i++)
            if (comp[i] >= 0 && size[uf_find(parent, i)] > COMPONENT_MAX && degree[i] > top) top = degree[i];
        for (int i = 0; i < n; i++)
            if (comp[i] >= 0 && size[uf_find(parent, i)] > COMPONENT_MAX && 2 * degree[i] >= top) {
                comp[i] = -1;
                nd++;
            }
        if (nd > DENSE_MAX) { /* no useful structure: all of A dense */
            for (int i = 0; i < n; i++) comp[i] = -1;
            nd = n;
            break;
        }
    }
    /* number the components and the nodes within them */
    for (int i = 0; i < n; i++) size[i] = -1; /* root -> component id */
    int *count = calloc((size_t)n + 1, sizeof(int));
    int dense = 0;
    for (int i = 0; i < n; i++) {
        if (comp[i] < 0) { local[i] = dense++; continue; }
        int r = uf_find(parent, i);
        if (size[r] < 0) size[r] = nc++;
        comp[i] = size[r];
        local[i] = count[comp[i]]++;
    }
    free(count); free(size); free(parent); free(degree);
    *nd_out = nd;
    return nc;
}

/* ---- factor layout ----
 * A (after the NZ values): a slot per component, k*k (A_cc's factor) then
 * k*nd (F_c); then S (ns x ns, ns = nd + the delayed nodes). A component
 * delayed in part (PARTIAL) keeps in its k*k: the factor of A_II (its nodes
 * without coupling to D, ki of them), A_IC (ki x kc, C: the coupled nodes)
 * and A_CC - A_CI A_II^-1 A_IC (kc x kc, for S); in its k*nd, A_cD as given.
 * IW: the header, component starts (nc + 1), the node at each position (n:
 * components in order, then D), a delay state per component (nc: ELIMINATED,
 * DELAYED or PARTIAL), a coupled-to-D flag per position (n), pivots (n for
 * the components' positions, then ns for S). */

enum { ELIMINATED = 0, DELAYED = 1, PARTIAL = 2 };

static size_t component_doubles(const int *start, int nc, int nd)
{
    size_t total = 0;
    for (int c = 0; c < nc; c++) {
        size_t k = (size_t)(start[c + 1] - start[c]);
        total += k * k + k * (size_t)nd;
    }
    return total;
}

static int iw_needed(int n, int nc) { return HEADER + (nc + 1) + n + nc + n + 2 * n + 1; }

/* start[c]: component c's first position (start[nc]: D's), from the partition
 * in IKEEP; returns the number of dense nodes. */
static int component_starts(int n, int nc, const int *comp, int *start)
{
    int nd = 0;
    memset(start, 0, (size_t)(nc + 1) * sizeof(int));
    for (int i = 0; i < n; i++) { if (comp[i] >= 0) start[comp[i] + 1]++; else nd++; }
    for (int c = 0; c < nc; c++) start[c + 1] += start[c];
    return nd;
}

/* ---- a component delayed in part ----
 * A component that cannot be eliminated whole (a strongly active row: slack
 * term s ~ 1e10 beside a multiplier y coupled to the variables) still has
 * nodes without coupling to D (the slack) whose own pivots are stable: MA27
 * eliminates those and delays only the rest (the multiplier), and so does
 * this solver. The delayed part is then A_CC - A_CI A_II^-1 A_IC with A_CD
 * unchanged, which halves S's order for such rows (S costs ns^3/3). */

/* Try to eliminate the uncoupled nodes I of the component whose block is
 * Bsave (k x k) and coupling C (k x nd): coupled[r] gets whether row r has an
 * entry in C; if I and C are both nonempty, A_II is nonsingular and
 * |A_II^-1 A_IC| <= 1/u, write the slot's k*k in B (layout above), A_II's
 * pivots in ipiv, add its negative eigenvalues to *neg and return kc = |C|;
 * else return -1 (the component is delayed whole). */
static int delay_partially(const double *Bsave, const double *C, double *B, int k, int nd, double u, int *coupled,
                           int *ipiv, int *neg)
{
    int kc = 0;
    for (int r = 0; r < k; r++) {
        coupled[r] = 0;
        for (int d = 0; d < nd; d++) if (C[r * nd + d] != 0.0) { coupled[r] = 1; break; }
        kc += coupled[r];
    }
    int ki = k - kc;
    if (ki == 0 || kc == 0) return -1;
    int in[COMPONENT_MAX], out[COMPONENT_MAX];
    for (int r = 0, a = 0, b = 0; r < k; r++) { if (coupled[r]) out[b++] = r; else in[a++] = r; }
    double *L = B, *AIC = B + (size_t)ki * ki, *R = AIC + (size_t)ki * kc;
    for (int i = 0; i < ki; i++)
        for (int j = 0; j < ki; j++) L[i * ki + j] = Bsave[in[i] * k + in[j]];
    int ineg = 0, izero = 0;
    bk_factor(L, ki, ipiv, &ineg, &izero);
    if (izero) return -1;
    double col[COMPONENT_MAX], g[COMPONENT_MAX * COMPONENT_MAX];
    for (int j = 0; j < kc; j++) { /* G = A_II^-1 A_IC, column by column */
        for (int i = 0; i < ki; i++) AIC[i * kc + j] = col[i] = Bsave[in[i] * k + out[j]];
        bk_solve(L, ki, ipiv, col, 1, 1);
        for (int i = 0; i < ki; i++) {
            if (u > 0.0 && fabs(col[i]) * u > 1.0) return -1;
            g[i * kc + j] = col[i];
        }
    }
    for (int a = 0; a < kc; a++) /* R = A_CC - A_IC^T G (lower triangle) */
        for (int b = 0; b <= a; b++) {
            double v = Bsave[out[a] * k + out[b]];
            for (int i = 0; i < ki; i++) v -= AIC[i * kc + a] * g[i * kc + b];
            R[a * kc + b] = v;
        }
    *neg += ineg;
    return kc;
}

/* Forward through a PARTIAL component's eliminated part, in place in its
 * right-hand side wc: w_I = A_II^-1 b_I, then b_C -= A_IC^T w_I. */
static void partial_forward(const double *B, int k, const int *coupled, const int *ipiv, double *wc, double *t)
{
    int kc = 0;
    for (int r = 0; r < k; r++) kc += coupled[r];
    int ki = k - kc;
    const double *AIC = B + (size_t)ki * ki;
    for (int r = 0, i = 0; r < k; r++) if (!coupled[r]) t[i++] = wc[r];
    bk_solve(B, ki, ipiv, t, 1, 1);
    for (int r = 0, i = 0; r < k; r++) if (!coupled[r]) wc[r] = t[i++];
    for (int r = 0, a = 0; r < k; r++) {
        if (!coupled[r]) continue;
        for (int i = 0; i < ki; i++) wc[r] -= AIC[i * kc + a] * t[i];
        a++;
    }
}

/* Backward, once S gave u_C (in wc's coupled rows): u_I = w_I - A_II^-1 A_IC u_C. */
static void partial_backward(const double *B, int k, const int *coupled, const int *ipiv, double *wc, double *t)
{
    int kc = 0;
    for (int r = 0; r < k; r++) kc += coupled[r];
    int ki = k - kc;
    const double *AIC = B + (size_t)ki * ki;
    for (int i = 0; i < ki; i++) t[i] = 0.0;
    for (int r = 0, a = 0; r < k; r++) {
        if (!coupled[r]) continue;
        for (int i = 0; i < ki; i++) t[i] += AIC[i * kc + a] * wc[r];
        a++;
    }
    bk_solve(B, ki, ipiv, t, 1, 1);
    for (int r = 0, i = 0; r < k; r++) if (!coupled[r]) wc[r] -= t[i++];
}

/* ---- the MA27 entry points ---- */

MA27_EXPORT void ma27id_(int *icntl, double *cntl)
{
    memset(icntl, 0, 30 * sizeof(int));
    memset(cntl, 0, 5 * sizeof(double));
    cntl[0] = 0.1;
}

MA27_EXPORT void ma27ad_(int *N, int *NZ, const int *irn, const int *icn, int *iw, int *liw, int *ikeep, int *iw1,
             int *nsteps, int *iflag, int *icntl, double *cntl, int *info, double *ops)
{
    (void)iw; (void)liw; (void)iw1; (void)icntl; (void)cntl; (void)iflag;
    int n = *N, nz = *NZ;
    memset(info, 0, 20 * sizeof(int));
    *nsteps = 1;
    *ops = 0.0;
    if (n <= 0) { info[4] = nz + 1; info[5] = HEADER + 2; return; }
    for (int e = 0; e < nz; e++)
        if (irn[e] < 1 || irn[e] > n || icn[e] < 1 || icn[e] > n) { info[0] = -1; info[1] = e + 1; return; }
    int nd = 0, nc = partition(n, nz, irn, icn, ikeep, ikeep + n, &nd);
    ikeep[2 * n] = nc;
    int *start = malloc(((size_t)nc + 1) * sizeof(int));
    component_starts(n, nc, ikeep, start);
    double flops = (double)nd * nd * nd / 3;
    for (int c = 0; c < nc; c++) {
        double k = start[c + 1] - start[c];
        flops += k * k * k / 3 + k * k * nd + k * (double)nd * nd;
    }
    /* room for S with some delayed nodes; ma27bd asks for more (INFO(1) = -4) if a factorization needs it */
    size_t ns = (size_t)nd + (size_t)(n - nd < 2 * nd + 16 ? n - nd : 2 * nd + 16);
    double la = (double)nz + (double)component_doubles(start, nc, nd) + (double)ns * ns + 1;
    free(start);
    if (la > 2147483647.0) { info[0] = -1; info[1] = n; return; } /* beyond an int LA: not this solver's kind */
    info[4] = (int)la;
    info[5] = iw_needed(n, nc);
    *ops = flops;
}

MA27_EXPORT void ma27bd_(int *N, int *NZ, const int *irn, const int *icn, double *a, int *la, int *iw, int *liw, int *ikeep,
             int *nsteps, int *maxfrt, int *iw1, int *icntl, double *cntl, int *info)
{
    (void)nsteps; (void)iw1; (void)icntl;
    int n = *N, nz = *NZ;
    memset(info, 0, 20 * sizeof(int));
    *maxfrt = 2 * (n > 0 ? n : 1);
    if (n <= 0) { iw[0] = 0; return; }
    int nc = ikeep[2 * n];
    const int *comp = ikeep, *local = ikeep + n;
    for (int e = 0; e < nz; e++)
        if (!isfinite(a[e])) { info[0] = -1; info[1] = e + 1; return; }
    int need_iw = iw_needed(n, nc);
    if (*liw < need_iw) { info[0] = -3; info[1] = need_iw; return; }
    int *start = iw + HEADER, *order = start + nc + 1, *delayed = order + n, *coupled = delayed + nc;
    int *ipiv = coupled + n;
    int nd = component_starts(n, nc, comp, start);
    for (int i = 0; i < n; i++) order[comp[i] >= 0 ? start[comp[i]] + local[i] : start[nc] + local[i]] = i;
    size_t slots = component_doubles(start, nc, nd);
    if ((size_t)*la < (size_t)nz + slots + (size_t)nd * nd + 1) {
        info[0] = -4; info[1] = (int)((size_t)nz + slots + (size_t)nd * nd + 1); return;
    }
    double *f = a + nz;
    memset(f, 0, slots * sizeof(double));
    size_t *off = malloc((size_t)(nc + 1) * sizeof(size_t));
    off[0] = 0;
    for (int c = 0; c < nc; c++) {
        size_t k = (size_t)(start[c + 1] - start[c]);
        off[c + 1] = off[c] + k * k + k * (size_t)nd;
    }
    double *Sd = calloc((size_t)nd * nd + 1, sizeof(double)); /* A_DD minus the eliminated components */
    for (int e = 0; e < nz; e++) {
        int i = irn[e] - 1, j = icn[e] - 1;
        double v = a[e];
        int ci = comp[i], cj = comp[j], li = local[i], lj = local[j];
        if (ci >= 0 && cj >= 0) {
            int k = start[ci + 1] - start[ci];
            double *B = f + off[ci];
            B[li * k + lj] += v;
            if (li != lj) B[lj * k + li] += v;
        } else if (ci >= 0) {
            int k = start[ci + 1] - start[ci];
            f[off[ci] + (size_t)k * k + (size_t)li * nd + lj] += v;
        } else if (cj >= 0) {
            int k = start[cj + 1] - start[cj];
            f[off[cj] + (size_t)k * k + (size_t)lj * nd + li] += v;
        } else {
            Sd[(size_t)li * nd + lj] += v;
            if (li != lj) Sd[(size_t)lj * nd + li] += v;
        }
    }
    double u = cntl[0] > 0.0 ? fmin(cntl[0], 0.5) : 0.0;
    int neg = 0, zero = 0, kdel = 0;
    double *Bsave = malloc((size_t)COMPONENT_MAX * COMPONENT_MAX * sizeof(double));
    double *C = malloc(((size_t)COMPONENT_MAX * (nd > 0 ? nd : 1)) * sizeof(double));
    for (int c = 0; c < nc; c++) {
        int k = start[c + 1] - start[c], cneg = 0, czero = 0;
        double *B = f + off[c], *F = B + (size_t)k * k, fmaxabs = 0.0;
        memcpy(Bsave, B, (size_t)k * k * sizeof(double));
        memcpy(C, F, (size_t)k * nd * sizeof(double));
        bk_factor(B, k, ipiv + start[c], &cneg, &czero);
        if (!czero) { /* F = A_cc^-1 C in place (F holds C) */
            bk_solve(B, k, ipiv + start[c], F, nd, nd);
            for (size_t e = 0; e < (size_t)k * nd; e++) /* fmax's: a NaN is passed over */
                if (fabs(F[e]) > fmaxabs) fmaxabs = fabs(F[e]);
        }
        delayed[c] = czero > 0 || (u > 0.0 && fmaxabs * u > 1.0) ? DELAYED : ELIMINATED;
        if (delayed[c]) { /* keep A_cD as given for S, and A_cc, or what is left of it after its stable part */
            memcpy(F, C, (size_t)k * nd * sizeof(double));
            int kc = delay_partially(Bsave, C, B, k, nd, u, coupled + start[c], ipiv + start[c], &neg);
            if (kc < 0) memcpy(B, Bsave, (size_t)k * k * sizeof(double));
            else delayed[c] = PARTIAL;
            kdel += kc < 0 ? k : kc;
            continue;
        }
        neg += cneg;
        for (int r = 0; r < k; r++) /* Sd -= C^T F (lower triangle) */
            for (int p = 0; p < nd; p++) {
                double cp = C[r * nd + p];
                if (cp == 0.0) continue;
                for (int q = 0; q <= p; q++) Sd[(size_t)p * nd + q] -= cp * F[r * nd + q];
            }
    }
    int ns = nd + kdel;
    size_t need_a = (size_t)nz + slots + (size_t)ns * ns + 1;
    if ((size_t)*la < need_a) { /* IPOPT enlarges A, refills it and calls again */
        info[0] = -4; info[1] = need_a > 2147483647u ? 2147483647 : (int)need_a;
        free(Sd); free(Bsave); free(C); free(off);
        return;
    }
    double *S = f + off[nc];
    memset(S, 0, (size_t)ns * ns * sizeof(double));
    for (int p = 0; p < nd; p++)
        for (int q = 0; q <= p; q++) S[(size_t)p * ns + q] = Sd[(size_t)p * nd + q];
    for (int c = 0, p0 = nd; c < nc; c++) { /* the delayed nodes and their coupling to D */
        if (!delayed[c]) continue;
        int k = start[c + 1] - start[c];
        const double *B = f + off[c], *Cc = B + (size_t)k * k;
        if (delayed[c] == DELAYED) {
            for (int r = 0; r < k; r++) {
                for (int d = 0; d < nd; d++) S[(size_t)(p0 + r) * ns + d] = Cc[r * nd + d];
                for (int q = 0; q <= r; q++) S[(size_t)(p0 + r) * ns + p0 + q] = B[r * k + q];
            }
            p0 += k;
            continue;
        }
        const int *cp = coupled + start[c];
        int kc = 0;
        for (int r = 0; r < k; r++) kc += cp[r];
        int ki = k - kc;
        const double *R = B + (size_t)ki * ki + (size_t)ki * kc; /* A_CC - A_CI A_II^-1 A_IC */
        for (int r = 0, a = 0; r < k; r++) {
            if (!cp[r]) continue;
            for (int d = 0; d < nd; d++) S[(size_t)(p0 + a) * ns + d] = Cc[r * nd + d];
            for (int q = 0; q <= a; q++) S[(size_t)(p0 + a) * ns + p0 + q] = R[a * kc + q];
            a++;
        }
        p0 += kc;
    }
    if (ns) bk_factor(S, ns, ipiv + n, &neg, &zero);
    free(Sd); free(Bsave); free(C); free(off);
    iw[0] = n; iw[1] = nc; iw[2] = nd; iw[3] = nz; iw[4] = ns;
    info[14] = neg;
    if (zero) { info[0] = 3; info[1] = n - zero; }
    info[8] = (int)need_a;
    info[9] = need_iw;
}

/* last: HSL's INFO, or IPOPT's CNTL before 3.14.14 (see the header): never written */
MA27_EXPORT void ma27cd_(int *N, double *a, int *la, int *iw, int *liw, double *w, int *maxfrt, double *rhs,
                         int *iw1, int *nsteps, int *icntl, void *last)
{
    (void)N; (void)la; (void)liw; (void)maxfrt; (void)iw1; (void)nsteps; (void)icntl; (void)last;
    int n = iw[0];
    if (n <= 0) return;
    int nc = iw[1], nd = iw[2], ns = iw[4];
    const int *start = iw + HEADER, *order = start + nc + 1, *delayed = order + n, *coupled = delayed + nc;
    const int *ipiv = coupled + n;
    const double *f = a + iw[3];
    double t[COMPONENT_MAX]; /* a PARTIAL component's eliminated part */
    for (int q = 0; q < n; q++) w[q] = rhs[order[q]]; /* permuted copy: components, then D */
    double *wd = w + start[nc], *z = w + n;        /* z: S's unknowns, D then the delayed nodes */
    size_t at = 0;
    for (int c = 0; c < nc; c++) { /* b_D -= F_c^T b_c, then w_c = A_cc^-1 b_c */
        int k = start[c + 1] - start[c];
        double *wc = w + start[c];
        const double *B = f + at, *F = B + (size_t)k * k;
        at += (size_t)k * k + (size_t)k * nd;
        if (delayed[c] == PARTIAL) partial_forward(B, k, coupled + start[c], ipiv + start[c], wc, t);
        if (delayed[c]) continue;
        for (int r = 0; r < k; r++)
            for (int d = 0; d < nd; d++) wd[d] -= F[r * nd + d] * wc[r];
        bk_solve(B, k, ipiv + start[c], wc, 1, 1);
    }
    memcpy(z, wd, (size_t)nd * sizeof(double));
    for (int c = 0, p0 = nd; c < nc; c++)
        if (delayed[c]) {
            int k = start[c + 1] - start[c];
            for (int r = 0; r < k; r++)
                if (delayed[c] == DELAYED || coupled[start[c] + r]) z[p0++] = w[start[c] + r];
        }
    if (ns) bk_solve(f + at, ns, ipiv + n, z, 1, 1);
    memcpy(wd, z, (size_t)nd * sizeof(double));
    at = 0;
    for (int c = 0, p0 = nd; c < nc; c++) { /* u_c = w_c - F_c u_D */
        int k = start[c + 1] - start[c];
        double *wc = w + start[c];
        const double *B = f + at, *F = B + (size_t)k * k;
        at += (size_t)k * k + (size_t)k * nd;
        if (delayed[c]) {
            for (int r = 0; r < k; r++)
                if (delayed[c] == DELAYED || coupled[start[c] + r]) wc[r] = z[p0++];
            if (delayed[c] == PARTIAL) partial_backward(B, k, coupled + start[c], ipiv + start[c], wc, t);
            continue;
        }
        for (int r = 0; r < k; r++)
            for (int d = 0; d < nd; d++) wc[r] -= F[r * nd + d] * wd[d];
    }
    for (int q = 0; q < n; q++) rhs[order[q]] = w[q];
}
