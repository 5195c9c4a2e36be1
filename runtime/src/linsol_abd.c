/*
 * linsol_abd.c -- a structured direct solver for the collocation Jacobian
 * as a SUNDIALS SUNLinearSolver ("ABD": bordered almost block diagonal),
 * with an optional fallback solver (KLU) for patterns that do not fit.
 *
 * Design.  The matrix M (CSR, natural row order) is read as
 *
 *     Pi M = [ A  B ]    A: NB x NB banded (lower kl, upper ku)
 *            [ C  D ]    B, D: the k trailing dense columns (unknowns,
 *                        continuation parameter); C, D: k border rows
 *
 * and factored by Gaussian elimination with partial pivoting inside the
 * band (row interchanges limited to the band, multipliers kept in place,
 * as LAPACK's dgbtrf), carrying B along and eliminating the border rows C
 * with the same pivots (so D becomes the Schur complement S = D - C A^-1 B,
 * factored by dense LU with partial pivoting).  Everything is taken from
 * the CSR pattern, nothing from a particular spec:
 *   - the k border columns are the trailing columns that are dense (at
 *     least NX/4 entries);
 *   - every row gets the span [lo, hi] of its non-border columns; rows
 *     spanning far more than the typical row (a condition that couples
 *     far-apart nodes, the arclength row) or with no band column become
 *     border rows, and the remaining border places are filled with the
 *     last rows in natural order (the conditions of the unknowns, which
 *     the residual order matches to the unknown columns);
 *   - the band rows are sorted by lo (counting sort), which for the
 *     collocation rows and the conditions at one end of a phase chain
 *     gives a band of width about 3n.
 * The analysis costs O(nnz + NX) and runs only when the pattern differs
 * from the stored copy (it also precomputes every entry's place in the
 * factor block, so loading the numbers is one indexed store per entry;
 * one pass over the entries copies the key and checks each row's order
 * and range); a
 * factorization costs O(NB kl (kl + ku + k)).  Its rows are short (~10
 * entries), so loop overhead rather than flops sets the cost: an
 * elimination step computes all its multipliers first and then updates
 * its rows (band and border rows alike) four and two at a time from one
 * pass over the pivot row, and the border size k is a constant of the
 * code for k = 1..3 (factor, band_solve); every entry gets the same
 * operations in the same order as row by row.  With SSE2 the row
 * updates and interchanges go in pairs from a 16-byte boundary (the row
 * width is odd, so a column has one phase in every band row), and the
 * forward solve runs over zero-padded multiplier columns as a fixed
 * number of aligned pairs (ML); the numbers are those of the scalar
 * loops.
 * An exactly zero pivot in one of the last ABD_TAIL band columns (the
 * tether's flat start: the states' band block is singular in its last
 * column, only the unknowns' columns make M regular) stops the band
 * elimination there: the remaining band rows and columns join the border
 * in a dense matrix of size nt + k (the tail, tail_factor), factored by
 * dense LU with partial pivoting instead of the Schur complement alone.
 * The pattern does not fit (mrt_abd_fits() == 0) when more rows are wide
 * than there are border columns, or the band would be wider than a few
 * typical rows.  The numbers do not suit when a band pivot is zero before
 * the tail (the band block is singular although M may not be) or tiny,
 * or the Schur complement exceeds ABD_MAX_GROWTH times the largest entry
 * of B, C, D and the pivots (a nearly singular band block, whose error
 * the Schur complement would carry).  In both cases setup hands the
 * matrix to the fallback solver, if one was given, and routes solves
 * there until the next setup; a rejected pattern stays with the fallback
 * until the pattern changes (a failed attempt costs a factorization).
 * Known limit: a band block that is ill-conditioned without a small pivot
 * or a large Schur complement is not detected (partial pivoting inside
 * the band is as stable as dgbtrf for the band block, but the Schur
 * approach is only as good as the band block's conditioning).
 *
 * det M = sign(Pi) det A det S: the sign comes from the row permutation,
 * the band interchanges and the pivots (mrt_abd_det_sign), in the natural
 * row order the residual uses, like the KLU reading in newton.c.
 *
 * Storage grows geometrically (x1.5) when a size exceeds its capacity and
 * is never freed before mrt_abd's free; a setup at an unchanged or smaller
 * size allocates nothing (mrt_abd_allocs counts the allocations).
 *
 * Why written here: SUNDIALS ships dense, band (no border) and general
 * sparse (KLU, SuperLU_MT) direct solvers; LAPACK's dgbtrf has no border
 * and would need the unknowns' columns inside the band (k dense columns
 * of N rows make the whole matrix dense in band form); COLROW/SOLVEBLOK
 * (Fortran, no packages on Debian) solve ABD matrices without the dense
 * border rows and columns of a continuation.  KLU, the general solver,
 * pays a symbolic analysis and a pivot search at every new mesh and
 * indirect addressing in every refactorization; here a band pivot search
 * is a scan of at most kl + 1 numbers and the analysis a counting sort.
 * Measured (callgrind, docs/performance.md): the linear solver's setups in
 * `./pull` cost 24% fewer instructions than KLU's (solves 10% fewer), the
 * whole run 9.5% fewer, CPU time about 0.85x.
 */
#include "mrt_internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <stdint.h>
#include <string.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <sunmatrix/sunmatrix_sparse.h>
#include <nvector/nvector_serial.h>

#define ABD_KMAX 64 /* most border columns */
#define ABD_KMAXL 256 /* most rows below a band pivot (kl) */
/* largest max |S| / max |M| accepted: beyond, the band block is nearly
 * singular and the Schur complement carries its error */
#define ABD_MAX_GROWTH 1e9
/* most trailing band columns an exactly zero pivot may move into the
 * dense part (the tail; see factor_k) */
#define ABD_TAIL 8

typedef struct abd {
  SUNLinearSolver fb; /* fallback (not owned), may be NULL */
  int mode;           /* MRT_ABD_AUTO / _ONLY / _OFF */
  int active;         /* 0 none, 1 the band factors, 2 the fallback */
  int fits;           /* the stored pattern fits */
  int last_flag;
  int sign;           /* sign of det M from the band factors */
  int rejected;       /* the numbers of this pattern did not suit */
  int uclean;         /* U is zero beyond each position's rend */
  double growth;      /* max |S| / max |M| of the last factorization */
  long allocs;
  /* pattern copy (key of the analysis) */
  sunindextype nx;
  int64_t nnz;
  int64_t *rp, *ci;
  int64_t *dst;         /* [nnz] where entry q goes in the factor block */
  sunindextype cap_nx;
  int64_t cap_nnz;
  /* analysis */
  sunindextype nb, k;  /* band size, border size */
  sunindextype kl, ku, w; /* band widths, row storage width 2kl+ku+1
                             rounded up to odd */
  int psign;            /* sign of the row permutation */
  sunindextype *perm;   /* [nx] position -> natural row */
  sunindextype *pos;    /* [nx] natural row -> position */
  sunindextype *lo, *hi; /* [nx] row spans; work */
  sunindextype *iwork;  /* [nx + 1] */
  unsigned char *seen;  /* [nx] */
  /* factors */
  double *U;            /* [nb * w]: position i holds columns i-kl .. */
  size_t cap_U;         /* (U, Cr, Bc and Sd are one block) */
  double *Bc;           /* [nb * k] band rows x border columns */
  double *Cr;           /* [k * nb] border rows x band columns */
  double *Dinv;         /* [nb] 1 / the band pivots (the back substitution
                           multiplies: a division per row was a fifth of
                           a solve's time, on its critical path) */
  /* ML: column j's multipliers of rows i = j+1 .. ilast[j] at
   * ML[j mlw + i - j - 1 + o(j)], zeros elsewhere in its mlw (even, >= kl +
   * 1) entries; o(j) in {0, 1} puts row a(j) = j + 1 - o(j) of the solve's
   * work vector at a 16-byte boundary (mlph: wv's phase), so that the
   * forward solve is a fixed number of aligned pairs */
  sunindextype mlw, mlph;
  double *ML;           /* [nb * mlw] the band multipliers by column (a copy
                           of those in U, contiguous for the solves) */
  double *Sd;           /* [k * k] Schur complement, then its LU */
  sunindextype *rend;   /* [nb] last column of each position's row */
  sunindextype *piv;    /* [nb] band interchanges */
  sunindextype *ilast;  /* [nb] last position with a row reaching column j */
  int spiv[ABD_KMAX];   /* Schur interchanges */
  /* the tail: with nt > 0, the band elimination stopped at an exactly
   * zero pivot in column nb0 = nb - nt, and the last nt band rows and
   * columns joined the border in the dense matrix Sx [(nt+k)^2] (its LU,
   * interchanges txpiv) instead of Sd */
  sunindextype nt, nb0;
  double *Sx;
  int txpiv[ABD_KMAX + ABD_TAIL];
  double *wv;           /* [nx] solve work */
} abd;

#define CONTENT(LS) ((abd *)(LS)->content)

/* ------------------------------------------------------------------ */
/* Storage                                                              */
/* ------------------------------------------------------------------ */

static int grow_arr(abd *a, void **p, size_t *cap, size_t need, size_t sz) {
  size_t c;
  void *q;
  if (need <= *cap && *p)
    return 0;
  c = *cap + *cap / 2;
  if (c < need)
    c = need;
  if (c < 1)
    c = 1;
  q = realloc(*p, c * sz);
  if (!q)
    return 1;
  *p = q;
  *cap = c;
  a->allocs++;
  return 0;
}

/* The per-row arrays, at a capacity in rows and nonzeros. */
static int reserve_rows(abd *a, sunindextype nx, int64_t nnz) {
  if (nx > a->cap_nx) {
    sunindextype c = a->cap_nx + a->cap_nx / 2;
    void *p[8];
    int i;
    if (c < nx)
      c = nx;
    p[0] = realloc(a->rp, sizeof(int64_t) * ((size_t)c + 1));
    if (p[0]) a->rp = p[0];
    p[1] = realloc(a->perm, sizeof(sunindextype) * (size_t)c);
    if (p[1]) a->perm = p[1];
    p[2] = realloc(a->pos, sizeof(sunindextype) * (size_t)c);
    if (p[2]) a->pos = p[2];
    p[3] = realloc(a->lo, sizeof(sunindextype) * (size_t)c);
    if (p[3]) a->lo = p[3];
    p[4] = realloc(a->hi, sizeof(sunindextype) * (size_t)c);
    if (p[4]) a->hi = p[4];
    p[5] = realloc(a->iwork, sizeof(sunindextype) * ((size_t)c + 1));
    if (p[5]) a->iwork = p[5];
    p[6] = realloc(a->seen, (size_t)c);
    if (p[6]) a->seen = p[6];
    /* the forward solve's pairs reach up to kl + 2 entries past nb: slack
     * (all of it zeroed here, so no entry the pairs touch is undefined;
     * entries past nb + k are never read into x) */
    p[7] = realloc(a->wv, sizeof(double) * ((size_t)c + ABD_KMAXL + 2));
    if (p[7]) {
      a->wv = p[7];
      memset(a->wv, 0, sizeof(double) * ((size_t)c + ABD_KMAXL + 2));
    }
    a->allocs++;
    for (i = 0; i < 8; i++)
      if (!p[i])
        return 1;
    {
      void *r = realloc(a->rend, sizeof(sunindextype) * (size_t)c);
      void *q = r ? realloc(a->piv, sizeof(sunindextype) * (size_t)c) : NULL;
      void *t = q ? realloc(a->ilast, sizeof(sunindextype) * (size_t)c) : NULL;
      if (r)
        a->rend = r;
      if (q)
        a->piv = q;
      if (t)
        a->ilast = t;
      if (!r || !q || !t)
        return 1;
    }
    a->cap_nx = c;
  }
  if (nnz > a->cap_nnz) {
    int64_t c = a->cap_nnz + a->cap_nnz / 2;
    int64_t *q;
    if (c < nnz)
      c = nnz;
    q = realloc(a->ci, sizeof(int64_t) * (size_t)c);
    if (!q)
      return 1;
    a->ci = q;
    q = realloc(a->dst, sizeof(int64_t) * (size_t)c);
    if (!q)
      return 1;
    a->dst = q;
    a->cap_nnz = c;
    a->allocs++;
  }
  return 0;
}

/* ------------------------------------------------------------------ */
/* Analysis                                                             */
/* ------------------------------------------------------------------ */

int mrt_perm_sign(const sunindextype *p, sunindextype n, unsigned char *seen) {
  sunindextype i;
  int s = 1;
  memset(seen, 0, (size_t)n);
  for (i = 0; i < n; i++) {
    sunindextype j = i, len = 0;
    if (seen[i])
      continue;
    while (!seen[j]) {
      seen[j] = 1;
      j = p[j];
      len++;
      if (j < 0 || j >= n)
        return 0;
    }
    if (len % 2 == 0)
      s = -s;
  }
  return s;
}

/* Read the pattern rp/ci (nx rows) into the band-plus-border form; sets
 * a->fits.  Returns 1 when out of memory. */
static int analyse(abd *a, sunindextype nx, const int64_t *rp,
                   const int64_t *ci) {
  const int64_t nnz = rp[nx];
  sunindextype i, c, k, nb, nw, kl, ku, s90, wide, *cnt;
  int64_t q;
  int sorted = 1;
  a->fits = 0;
  a->rejected = 0;
  a->uclean = 0;
  a->nx = 0; /* no valid key until the end */
  if (nx <= 0 || nnz < 0)
    return 0;
  if (reserve_rows(a, nx, nnz))
    return 1;
  memcpy(a->rp, rp, sizeof(int64_t) * ((size_t)nx + 1));
  a->nnz = nnz;
  a->nx = nx;
  /* one pass over the entries: the key's copy, and whether every row's
   * columns ascend (the CSR the collocation builds), so that a row's
   * range is checked and its span over the band columns read off its
   * ends; a row that does not ascend has each entry checked */
  {
    int64_t *restrict kc = a->ci;
    for (i = 0; i < nx; i++) {
      const int64_t e = rp[i + 1];
      int64_t prev = -1;
      int up = 1;
      for (q = rp[i]; q < e; q++) {
        const int64_t cq = ci[q];
        kc[q] = cq;
        up &= cq > prev;
        prev = cq;
      }
      if (!up) {
        sorted = 0;
        for (q = rp[i]; q < e; q++)
          if (ci[q] < 0 || ci[q] >= nx)
            break;
      }
      if (up ? prev >= nx : q < e) { /* a column out of range */
        memcpy(kc + e, ci + e, sizeof(int64_t) * (size_t)(nnz - e));
        return 0;
      }
    }
  }
  /* border columns: the trailing run of dense columns (at most ABD_KMAX
   * of them fit).  Only the last ABD_KMAX + 1 columns' counts decide,
   * and in ascending rows those entries are each row's last ones. */
  cnt = a->iwork;
  {
    const sunindextype c0 = nx - 1 - ABD_KMAX > 0 ? nx - 1 - ABD_KMAX : 0;
    memset(cnt + c0, 0, sizeof(sunindextype) * (size_t)(nx - c0));
    for (i = 0; i < nx; i++)
      if (sorted)
        for (q = rp[i + 1] - 1; q >= rp[i] && ci[q] >= c0; q--)
          cnt[ci[q]]++;
      else
        for (q = rp[i]; q < rp[i + 1]; q++)
          if (ci[q] >= c0)
            cnt[ci[q]]++;
    for (k = 0; k < nx && k <= ABD_KMAX && 4 * cnt[nx - 1 - k] >= nx; k++)
      ;
  }
  if (k > ABD_KMAX)
    return 0;
  nb = nx - k;
  /* row spans over the band columns; histogram of spans */
  memset(cnt, 0, sizeof(sunindextype) * ((size_t)nb + 1));
  for (i = 0; i < nx; i++) {
    sunindextype l = nb, h = -1;
    if (sorted) { /* the first column, the last one before the border */
      int64_t e = rp[i + 1];
      while (e > rp[i] && ci[e - 1] >= nb)
        e--;
      if (e > rp[i]) {
        l = (sunindextype)ci[rp[i]];
        h = (sunindextype)ci[e - 1];
      }
    } else
      for (q = rp[i]; q < rp[i + 1]; q++) {
        c = (sunindextype)ci[q];
        if (c < nb) {
          if (c < l)
            l = c;
          if (c > h)
            h = c;
        }
      }
    a->lo[i] = l;
    a->hi[i] = h;
    if (h >= 0)
      cnt[h - l]++;
  }
  /* the typical span: 90% of the rows with band entries span no more */
  {
    sunindextype tot = 0, acc = 0;
    for (c = 0; c <= nb; c++)
      tot += cnt[c];
    for (s90 = 0; s90 < nb; s90++) {
      acc += cnt[s90];
      if (10 * acc >= 9 * tot)
        break;
    }
  }
  wide = 2 * s90 + 8;
  /* border rows: wide rows and rows without band columns, then the last
   * rows in natural order; seen[i] = 1 marks a border row */
  memset(a->seen, 0, (size_t)nx);
  nw = 0;
  for (i = 0; i < nx; i++)
    if (a->hi[i] < 0 || a->hi[i] - a->lo[i] > wide) {
      a->seen[i] = 1;
      nw++;
    }
  if (nw > k)
    return 0;
  for (i = nx - 1; i >= 0 && nw < k; i--)
    if (!a->seen[i]) {
      a->seen[i] = 1;
      nw++;
    }
  /* band rows by lo (stable counting sort), then the border rows */
  memset(cnt, 0, sizeof(sunindextype) * ((size_t)nb + 1));
  for (i = 0; i < nx; i++)
    if (!a->seen[i])
      cnt[a->lo[i] + 1]++;
  for (c = 0; c < nb; c++)
    cnt[c + 1] += cnt[c];
  {
    sunindextype b = nb;
    for (i = 0; i < nx; i++) {
      sunindextype p = a->seen[i] ? b++ : cnt[a->lo[i]]++;
      a->perm[p] = i;
      a->pos[i] = p;
    }
  }
  /* cnt[c] is now the number of band rows with lo <= c: the rows that
   * reach column j sit at positions < cnt[j] (fill only grows rightwards
   * and interchanges stay among those rows) */
  for (c = 0; c < nb; c++)
    a->ilast[c] = cnt[c] - 1;
  kl = 0;
  ku = 0;
  for (i = 0; i < nx; i++)
    if (!a->seen[i]) {
      sunindextype p = a->pos[i];
      if (p - a->lo[i] > kl)
        kl = p - a->lo[i];
      if (a->hi[i] - p > ku)
        ku = a->hi[i] - p;
    }
  if (nb > 0 && kl + ku > 4 * (s90 + 1) + 16)
    return 0;
  if (kl >= ABD_KMAXL) /* the factorization's row list */
    return 0;
  a->nb = nb;
  a->k = k;
  a->kl = kl;
  a->ku = ku;
  /* odd: a position's row then starts one entry before the previous one's
   * mod 2 (the stride w - 1 is even), so a column is at the same 16-byte
   * phase in every band row (the paired row updates, factor_k) */
  a->w = 2 * kl + ku + 1 + (ku % 2);
  a->psign = mrt_perm_sign(a->perm, nx, a->seen);
  /* factor storage */
  {
    size_t nU = (size_t)nb * (size_t)a->w, nC = (size_t)k * (size_t)nb;
    size_t nB = (size_t)nb * (size_t)k + (size_t)k * (size_t)k;
    size_t nL;
    a->mlw = 2 * ((kl + 2) / 2);
    nL = (size_t)nb * (size_t)a->mlw;
    /* U | Cr | Bc | Sd in one block */
    const size_t nX = ((size_t)k + ABD_TAIL) * ((size_t)k + ABD_TAIL);
    if (grow_arr(a, (void **)&a->U, &a->cap_U,
                 nU + nC + nB + nL + (size_t)nb + nX, sizeof(double)))
      return 1;
    a->Cr = a->U + nU;
    a->Bc = a->Cr + nC;
    a->Sd = a->Bc + (size_t)nb * (size_t)k;
    a->ML = a->Sd + (size_t)k * (size_t)k;
    a->Dinv = a->ML + nL;
    a->Sx = a->Dinv + nb;
    /* each entry's place in the block: the scatter is one indexed store */
    for (i = 0; i < nx; i++) {
      const sunindextype p = a->pos[i];
      /* the row's place for band column 0 and for border column nb */
      const int64_t band0 = p < nb ? (int64_t)p * a->w - (p - kl)
                                   : (int64_t)nU + (int64_t)(p - nb) * nb;
      const int64_t bord0 =
          (p < nb ? (int64_t)(nU + nC) + (int64_t)p * k
                  : (int64_t)(nU + nC + (size_t)nb * (size_t)k) +
                        (int64_t)(p - nb) * k) -
          nb;
      int64_t *restrict dq = a->dst;
      const int64_t e = rp[i + 1];
      q = rp[i];
      if (sorted) { /* the band columns, then the (few) border ones */
        int64_t s = e;
        while (s > q && ci[s - 1] >= nb)
          s--;
#if defined(__SSE2__)
        {
          const __m128i b0 = _mm_set1_epi64x(band0);
          for (; q + 2 <= s; q += 2)
            _mm_storeu_si128((__m128i *)(void *)(dq + q),
                             _mm_add_epi64(b0, _mm_loadu_si128(
                                 (const __m128i *)(const void *)(ci + q))));
        }
#endif
        for (; q < s; q++)
          dq[q] = band0 + ci[q];
        for (; q < e; q++)
          dq[q] = bord0 + ci[q];
      }
      for (; q < e; q++)
        dq[q] = (ci[q] < nb ? band0 : bord0) + ci[q];
    }
  }
  a->fits = 1;
  return 0;
}

/* ------------------------------------------------------------------ */
/* Factorization and solve                                              */
/* ------------------------------------------------------------------ */

#if defined(__GNUC__)
#define ABD_INLINE static inline __attribute__((always_inline))
#else
#define ABD_INLINE static inline
#endif

/* y[0..len) -= l x[0..len) (inlined: the rows are short, ~10 entries,
 * and a call cost as much as the loop).  The pairs start at a 16-byte
 * boundary of y: successive eliminations (and the forward solve) update
 * the same row or vector from one entry further on each time, and a
 * 16-byte load straddling two earlier 8-byte or misaligned stores cannot
 * take their data from the store buffer (a stall of ~15 cycles each);
 * which entries go in pairs does not change any number. */
ABD_INLINE void axpy_neg(double *restrict y, const double *restrict x,
                         double l, sunindextype len) {
  sunindextype c = 0;
  if (len > 0 && ((uintptr_t)y & 15) != 0) {
    y[0] -= l * x[0];
    c = 1;
  }
  for (; c + 4 <= len; c += 4) {
    y[c] -= l * x[c];
    y[c + 1] -= l * x[c + 1];
    y[c + 2] -= l * x[c + 2];
    y[c + 3] -= l * x[c + 3];
  }
  for (; c < len; c++)
    y[c] -= l * x[c];
}

/* y0 -= l0 x, y1 -= l1 x (two rows of one elimination step; in pairs
 * as axpy4_neg) */
ABD_INLINE void axpy2_neg(double *restrict y0, double *restrict y1,
                          const double *restrict x, double l0, double l1,
                          sunindextype len) {
  sunindextype c = 0;
#if defined(__SSE2__)
  const uintptr_t ph = (uintptr_t)x & 15;
  if (len >= 3 && ((uintptr_t)y0 & 15) == ph && ((uintptr_t)y1 & 15) == ph &&
      (ph & 7) == 0) {
    const __m128d m0 = _mm_set1_pd(l0), m1 = _mm_set1_pd(l1);
    if (ph) {
      const double xc = x[0];
      y0[0] -= l0 * xc;
      y1[0] -= l1 * xc;
      c = 1;
    }
    for (; c + 2 <= len; c += 2) {
      const __m128d xc = _mm_load_pd(x + c);
      _mm_store_pd(y0 + c, _mm_sub_pd(_mm_load_pd(y0 + c), _mm_mul_pd(m0, xc)));
      _mm_store_pd(y1 + c, _mm_sub_pd(_mm_load_pd(y1 + c), _mm_mul_pd(m1, xc)));
    }
  }
#endif
  for (; c < len; c++) {
    const double xc = x[c];
    y0[c] -= l0 * xc;
    y1[c] -= l1 * xc;
  }
}

/* four rows r[0..3] (each r[i] + 1 the row, r[i][0] its multiplier).
 * With SSE2 and the rows and x at one 16-byte phase (band rows of U: the
 * stride w - 1 is even), in pairs from a 16-byte boundary: each entry gets
 * the same multiply and subtract, and a pair's load finds the pair an
 * earlier step stored whole (store forwarding; see axpy_neg). */
ABD_INLINE void axpy4_neg(double *const *r, const double *restrict x,
                          sunindextype len) {
  double *restrict y0 = r[0] + 1, *restrict y1 = r[1] + 1;
  double *restrict y2 = r[2] + 1, *restrict y3 = r[3] + 1;
  const double l0 = r[0][0], l1 = r[1][0], l2 = r[2][0], l3 = r[3][0];
  sunindextype c = 0;
#if defined(__SSE2__)
  const uintptr_t ph = (uintptr_t)x & 15;
  if (len >= 3 && ((uintptr_t)y0 & 15) == ph && ((uintptr_t)y1 & 15) == ph &&
      ((uintptr_t)y2 & 15) == ph && ((uintptr_t)y3 & 15) == ph &&
      (ph & 7) == 0) {
    const __m128d m0 = _mm_set1_pd(l0), m1 = _mm_set1_pd(l1);
    const __m128d m2 = _mm_set1_pd(l2), m3 = _mm_set1_pd(l3);
    if (ph) {
      const double xc = x[0];
      y0[0] -= l0 * xc;
      y1[0] -= l1 * xc;
      y2[0] -= l2 * xc;
      y3[0] -= l3 * xc;
      c = 1;
    }
    for (; c + 2 <= len; c += 2) {
      const __m128d xc = _mm_load_pd(x + c);
      _mm_store_pd(y0 + c, _mm_sub_pd(_mm_load_pd(y0 + c), _mm_mul_pd(m0, xc)));
      _mm_store_pd(y1 + c, _mm_sub_pd(_mm_load_pd(y1 + c), _mm_mul_pd(m1, xc)));
      _mm_store_pd(y2 + c, _mm_sub_pd(_mm_load_pd(y2 + c), _mm_mul_pd(m2, xc)));
      _mm_store_pd(y3 + c, _mm_sub_pd(_mm_load_pd(y3 + c), _mm_mul_pd(m3, xc)));
    }
  }
#endif
  for (; c < len; c++) {
    const double xc = x[c];
    y0[c] -= l0 * xc;
    y1[c] -= l1 * xc;
    y2[c] -= l2 * xc;
    y3[c] -= l3 * xc;
  }
}

/* x[0..len) . y[0..len) */
ABD_INLINE double dot(const double *restrict x, const double *restrict y,
                      sunindextype len) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  sunindextype c = 0;
  for (; c + 4 <= len; c += 4) {
    s0 += x[c] * y[c];
    s1 += x[c + 1] * y[c + 1];
    s2 += x[c + 2] * y[c + 2];
    s3 += x[c + 3] * y[c + 3];
  }
  for (; c < len; c++)
    s0 += x[c] * y[c];
  return (s0 + s1) + (s2 + s3);
}

/* The same for the few border columns (usually 1 to 3). */
static inline void border_axpy(double *restrict y, const double *restrict x,
                               double l, sunindextype k) {
  switch (k) {
  case 0:
    return;
  case 1:
    y[0] -= l * x[0];
    return;
  case 2:
    y[0] -= l * x[0];
    y[1] -= l * x[1];
    return;
  case 3:
    y[0] -= l * x[0];
    y[1] -= l * x[1];
    y[2] -= l * x[2];
    return;
  default:
    axpy_neg(y, x, l, k);
  }
}

/* Dense LU with partial pivoting of the m x m row-major X in place (the
 * multipliers below the diagonal, U on and above it; P X = L U with the
 * interchanges in piv), for the Schur complement and the tail.  *sign
 * takes the interchanges' and the pivots' signs.  1 when a pivot is zero,
 * not finite or below 16 eps^2 of smax, the largest entry of X. */
static inline int dense_lu(double *X, sunindextype m, double smax, int *piv,
                           int *sign) {
  sunindextype i, j, u;
  for (j = 0; j < m; j++) {
    sunindextype p = j;
    double amax = 0.0, d;
    for (i = j; i < m; i++)
      if (fabs(X[(size_t)i * m + j]) > amax) {
        amax = fabs(X[(size_t)i * m + j]);
        p = i;
      }
    if (!(amax > 0.0) || !(amax < HUGE_VAL) ||
        !(amax > 16.0 * DBL_EPSILON * DBL_EPSILON * smax))
      return 1;
    piv[j] = (int)p;
    if (p != j) {
      for (u = 0; u < m; u++) {
        double t = X[(size_t)j * m + u];
        X[(size_t)j * m + u] = X[(size_t)p * m + u];
        X[(size_t)p * m + u] = t;
      }
      *sign = -*sign;
    }
    d = X[(size_t)j * m + j];
    if (d < 0.0)
      *sign = -*sign;
    for (i = j + 1; i < m; i++) {
      double l = X[(size_t)i * m + j] / d;
      X[(size_t)i * m + j] = l;
      if (l != 0.0)
        for (u = j + 1; u < m; u++)
          X[(size_t)i * m + u] -= l * X[(size_t)j * m + u];
    }
  }
  return 0;
}

/* v = X^-1 v with dense_lu's factors of X (m x m) and interchanges piv */
static inline void dense_lu_solve(const double *X, sunindextype m,
                                  const int *piv, double *v) {
  sunindextype i, j;
  for (j = 0; j < m; j++) {
    const sunindextype p = piv[j];
    if (p != j) {
      double t = v[j];
      v[j] = v[p];
      v[p] = t;
    }
  }
  for (j = 0; j < m; j++)
    for (i = j + 1; i < m; i++)
      v[i] -= X[(size_t)i * m + j] * v[j];
  for (j = m - 1; j >= 0; j--) {
    double s = v[j];
    for (i = j + 1; i < m; i++)
      s -= X[(size_t)j * m + i] * v[i];
    v[j] = s / X[(size_t)j * m + j];
  }
}

/* The tail: the band elimination stopped at column nb0 = nb - nt (an
 * exactly zero pivot there).  The last nt band rows and columns, as the
 * elimination left them, and the border make the dense matrix
 *     Sx = [ U(nb0.., nb0..)   Bc(nb0..)  ]      (nt + k square)
 *          [ Cr(.., nb0..)     Sd         ]
 * (the Schur complement of the band block's first nb0 columns), factored
 * by dense LU with partial pivoting; *sign takes its interchanges and
 * pivots' signs.  1 when Sx is singular or grew beyond ABD_MAX_GROWTH. */
static int tail_factor(abd *a, sunindextype k, double mmax, int *sign) {
  const sunindextype nb = a->nb, kl = a->kl, w = a->w, nt = a->nt;
  const sunindextype nb0 = nb - nt, m = nt + k;
  double *X = a->Sx, smax = 0.0;
  sunindextype i, j, u;
  for (i = 0; i < nt; i++) {
    const double *Ui = a->U + (size_t)(nb0 + i) * w - (nb0 + i - kl);
    for (j = 0; j < nt; j++) {
      /* stored columns of position p: p - kl .. p - kl + w - 1 */
      const sunindextype c = nb0 + j, p = nb0 + i;
      X[(size_t)i * m + j] = c >= p - kl && c < p - kl + w ? Ui[c] : 0.0;
    }
    for (u = 0; u < k; u++)
      X[(size_t)i * m + nt + u] = a->Bc[(size_t)(nb0 + i) * k + u];
  }
  for (i = 0; i < k; i++) {
    for (j = 0; j < nt; j++)
      X[(size_t)(nt + i) * m + j] = a->Cr[(size_t)i * nb + nb0 + j];
    for (u = 0; u < k; u++)
      X[(size_t)(nt + i) * m + nt + u] = a->Sd[(size_t)i * k + u];
  }
  for (i = 0; i < m * m; i++) {
    if (!isfinite(X[i]))
      return 1;
    if (fabs(X[i]) > smax)
      smax = fabs(X[i]);
  }
  a->growth = mmax > 0.0 ? smax / mmax : 0.0;
  if (!(a->growth <= ABD_MAX_GROWTH))
    return 1;
  return dense_lu(X, m, smax, a->txpiv, sign);
  return 0;
}

/* Scatter the values and factor; 0 on success, 1 when a pivot is zero or
 * tiny (the band block or the Schur complement is singular). */
ABD_INLINE int factor_k(abd *a, const double *v, const sunindextype k) {
  const sunindextype nb = a->nb, kl = a->kl, w = a->w;
  const int64_t *dst = a->dst, nnz = a->nnz;
  double *U = a->U, *Bc = a->Bc, *Cr = a->Cr, *Sd = a->Sd, *ML = a->ML;
  sunindextype i, j, r, u, nt = 0;
  const sunindextype mlw = a->mlw;
  const sunindextype ph = (sunindextype)(((uintptr_t)a->wv >> 3) & 1);
  int64_t q;
  int sign = a->psign;
  /* after a factorization of this pattern, position i wrote only
   * columns i-kl .. rend[i] */
  if (!a->uclean) {
    memset(U, 0, sizeof(double) * (size_t)nb * (size_t)w);
    memset(ML, 0, sizeof(double) * (size_t)nb * (size_t)mlw);
  }
  else
    for (i = 0; i < nb; i++) {
      /* rows of ~20 entries: a loop, not a memset call per row (the
       * calls were 1.5% of ./pull's instructions) */
      double *Ui = U + (size_t)i * w;
      const sunindextype len = a->rend[i] - (i - kl) + 1;
      sunindextype c = 0;
      for (; c + 2 <= len; c += 2) {
        Ui[c] = 0.0;
        Ui[c + 1] = 0.0;
      }
      if (c < len)
        Ui[c] = 0.0;
    }
  a->uclean = 1;
  memset(Cr, 0, sizeof(double) *
                    ((size_t)k * (size_t)nb + (size_t)nb * (size_t)k +
                     (size_t)k * (size_t)k));
  double mmax = 0.0;
  /* every entry has its own place (a CSR pattern has no duplicates) */
  for (q = 0; q < nnz; q++)
    U[dst[q]] = v[q];
  for (i = 0; i < nb; i++)
    a->rend[i] = a->hi[a->perm[i]];
  {
    double m0 = 0.0, m1 = 0.0;
    const sunindextype nc = k * nb * 2 + k * k; /* Cr, Bc, Sd */
    for (i = 0; i + 2 <= nc; i += 2) {
      const double t0 = fabs(Cr[i]), t1 = fabs(Cr[i + 1]);
      m0 = t0 > m0 ? t0 : m0;
      m1 = t1 > m1 ? t1 : m1;
    }
    if (i < nc && fabs(Cr[i]) > m0)
      m0 = fabs(Cr[i]);
    mmax = m0 > m1 ? m0 : m1;
  }
  /* band elimination, border rows alongside */
  for (j = 0; j < nb; j++) {
    sunindextype iend = a->ilast[j], p = j, jend;
    double amax = 0.0, d, *Uj;
    for (i = j; i <= iend; i++) { /* the first largest, without a branch */
      const double t = fabs(U[(size_t)i * w + (j - i + kl)]);
      p = t > amax ? i : p;
      amax = t > amax ? t : amax;
    }
    /* a zero pivot: the band block is singular; a merely tiny one shows
     * in the Schur complement's growth below (with no border, M is the
     * band block and as ill-conditioned as the pivot says) */
    if (!(amax > 0.0) || !(amax < HUGE_VAL)) {
      /* exactly zero in one of the last few columns (the tether's flat
       * start: the last one): the rest of the band joins the border */
      if (amax == 0.0 && nb - j <= ABD_TAIL) {
        nt = nb - j;
        break;
      }
      return 1;
    }
    if (amax > mmax)
      mmax = amax;
    a->piv[j] = p;
    if (p != j) {
      double *Ua = U + (size_t)j * w - (j - kl), *Ub = U + (size_t)p * w - (p - kl);
      sunindextype c = j, e = a->rend[j] > a->rend[p] ? a->rend[j] : a->rend[p];
#if defined(__SSE2__)
      /* two band rows: one phase; pairs from a 16-byte boundary as the
       * row updates (a later pair load then finds one pair store) */
      if ((((uintptr_t)(Ua + c) ^ (uintptr_t)(Ub + c)) & 15) == 0 &&
          (((uintptr_t)(Ua + c)) & 7) == 0) {
        if (((uintptr_t)(Ua + c) & 15) != 0 && c <= e) {
          double t = Ua[c];
          Ua[c] = Ub[c];
          Ub[c] = t;
          c++;
        }
        for (; c + 1 <= e; c += 2) {
          const __m128d ta = _mm_load_pd(Ua + c), tb = _mm_load_pd(Ub + c);
          _mm_store_pd(Ua + c, tb);
          _mm_store_pd(Ub + c, ta);
        }
      }
#endif
      for (; c <= e; c++) {
        double t = Ua[c];
        Ua[c] = Ub[c];
        Ub[c] = t;
      }
      for (u = 0; u < k; u++) {
        double t = Bc[(size_t)j * k + u];
        Bc[(size_t)j * k + u] = Bc[(size_t)p * k + u];
        Bc[(size_t)p * k + u] = t;
      }
      a->rend[j] = a->rend[p] = e;
      sign = -sign;
    }
    Uj = U + (size_t)j * w - (j - kl);
    d = Uj[j];
    if (d < 0.0)
      sign = -sign;
    a->Dinv[j] = 1.0 / d;
    d = a->Dinv[j]; /* the multipliers below: products, not divisions */
    jend = a->rend[j];
    {
      /* the multipliers first, then the rows with one four and two at a
       * time: one loop (its set-up, the loads of the pivot row) serves
       * several rows; each entry gets the same one operation as row by
       * row.  The rows (distinct rows of U or Cr) do not overlap each
       * other or the pivot row: restrict holds. */
      double *rows[ABD_KMAXL + ABD_KMAX]; /* rows + j: their columns */
      double *MLj = ML + (size_t)j * mlw;
      sunindextype nr = 0, t;
      /* the rows' places (a function of the pattern) get their
       * multipliers or 0; the rest of the column stays the zeros of the
       * first factorization of the pattern */
      MLj += (j + 1 + ph) & 1; /* o(j) */
      for (i = j + 1; i <= iend; i++) {
        double *Ui = U + (size_t)i * w - (i - kl);
        double l = Ui[j];
        if (l == 0.0) {
          MLj[i - j - 1] = 0.0;
          continue;
        }
        l *= d;
        Ui[j] = l; /* the multiplier, in place */
        MLj[i - j - 1] = l;
        border_axpy(Bc + (size_t)i * k, Bc + (size_t)j * k, l, k);
        if (a->rend[i] < jend)
          a->rend[i] = jend;
        rows[nr++] = Ui + j;
      }
      /* the border rows alongside, with the same pivots */
      for (r = 0; r < k; r++) {
        double *Ci = Cr + (size_t)r * nb;
        double l = Ci[j];
        if (l == 0.0)
          continue;
        l *= d;
        Ci[j] = l;
        border_axpy(Sd + (size_t)r * k, Bc + (size_t)j * k, l, k);
        rows[nr++] = Ci + j;
      }
      for (t = 0; t + 4 <= nr; t += 4)
        axpy4_neg(rows + t, Uj + j + 1, jend - j);
      for (; t + 2 <= nr; t += 2)
        axpy2_neg(rows[t] + 1, rows[t + 1] + 1, Uj + j + 1, rows[t][0],
                  rows[t + 1][0], jend - j);
      if (t < nr)
        axpy_neg(rows[t] + 1, Uj + j + 1, rows[t][0], jend - j);
    }
  }
  a->nt = nt;
  a->nb0 = nb - nt;
  if (nt > 0) {
    if (tail_factor(a, k, mmax, &sign))
      return 1;
    a->sign = sign;
    return 0;
  }
  /* dense LU of the Schur complement, partial pivoting */
  {
    double smax = 0.0;
    for (i = 0; i < k * k; i++)
      if (fabs(Sd[i]) > smax)
        smax = fabs(Sd[i]);
    a->growth = mmax > 0.0 ? smax / mmax : 0.0;
    /* a nearly singular band block shows as a huge C A^-1 B */
    if (!(a->growth <= ABD_MAX_GROWTH))
      return 1;
    if (dense_lu(Sd, k, smax, a->spiv, &sign))
      return 1;
  }
  a->sign = sign;
  return 0;
}

/* The factorization with the border size k a constant where it is small
 * (1 to 3 border columns: every shipped spec; the border loops unroll). */
static int factor(abd *a, const double *v) {
  switch (a->k) {
  case 1:
    return factor_k(a, v, 1);
  case 2:
    return factor_k(a, v, 2);
  case 3:
    return factor_k(a, v, 3);
  default:
    return factor_k(a, v, a->k);
  }
}

/* x = M^-1 b (x and b may be the same array). */
ABD_INLINE void band_solve_k(abd *a, double *x, const double *b,
                             const sunindextype k) {
  const sunindextype nb = a->nb, kl = a->kl, w = a->w;
  const double *U = a->U, *Bc = a->Bc, *Cr = a->Cr, *Sd = a->Sd, *ML = a->ML;
  double *y = a->wv, *z = a->wv + nb;
  double zk[ABD_KMAX]; /* the border's values in registers (k constant) */
  const sunindextype nb0 = a->nb0, mlw = a->mlw;
  const sunindextype ph = (sunindextype)(((uintptr_t)y >> 3) & 1);
  sunindextype i, j, r, u;
  for (i = 0; i < nb + k; i++)
    y[i] = b[a->perm[i]];
  for (r = 0; r < k; r++)
    zk[r] = z[r];
  for (j = 0; j < nb0; j++) {
    sunindextype p = a->piv[j];
    double t;
    if (p != j) {
      t = y[j];
      y[j] = y[p];
      y[p] = t;
    }
    t = y[j];
    if (t == 0.0)
      continue;
    {
      /* rows a(j) .. a(j) + mlw - 1 (the multipliers of rows beyond
       * ilast[j] and row j itself are zeros there: y -= t * 0 leaves them
       * as they are), in aligned pairs (see axpy_neg) */
      double *restrict ya = y + j + 1 - ((j + 1 + ph) & 1);
      const double *restrict m = ML + (size_t)j * mlw;
      sunindextype c;
#if defined(__SSE2__)
      const __m128d tv = _mm_set1_pd(t);
      for (c = 0; c < mlw; c += 2)
        _mm_store_pd(ya + c, _mm_sub_pd(_mm_load_pd(ya + c),
                                        _mm_mul_pd(tv, _mm_loadu_pd(m + c))));
#else
      for (c = 0; c < mlw; c++)
        ya[c] -= t * m[c];
#endif
    }
    for (r = 0; r < k; r++)
      zk[r] -= Cr[(size_t)r * nb + j] * t;
  }
  for (r = 0; r < k; r++)
    z[r] = zk[r];
  if (a->nt > 0) {
    /* the tail: y[nb0 .. nb) and z are consecutive in wv */
    const sunindextype nt = a->nt;
    dense_lu_solve(a->Sx, nt + k, a->txpiv, y + nb0);
    for (i = 0; i < nt; i++)
      x[nb0 + i] = y[nb0 + i];
    for (u = 0; u < k; u++)
      x[nb + u] = zk[u] = z[u];
    goto back;
  }
  /* S z = z (the Schur factors are of the row-swapped S: P S = L U) */
  dense_lu_solve(Sd, k, a->spiv, z);
  for (u = 0; u < k; u++)
    x[nb + u] = zk[u] = z[u];
back:
  for (j = nb0 - 1; j >= 0; j--) {
    const double *Uj = U + (size_t)j * w - (j - kl);
    const double *Bj = Bc + (size_t)j * k;
    const sunindextype len = a->rend[j] - j;
    double s = y[j];
    /* x[j+1] (and x[j+2]) were just stored: taken as scalars last, so
     * that the chain from one row to the next is a multiply-subtract and
     * the vector loads of the dot do not wait on those stores */
    for (u = 0; u < k; u++)
      s -= Bj[u] * zk[u];
    if (len > 2)
      s -= dot(Uj + j + 3, x + j + 3, len - 2);
    if (len > 1)
      s -= Uj[j + 2] * x[j + 2];
    if (len > 0)
      s -= Uj[j + 1] * x[j + 1];
    x[j] = s * a->Dinv[j];
  }
}

/* The solve with a constant border size, as factor. */
static void band_solve(abd *a, double *x, const double *b) {
  switch (a->k) {
  case 1:
    band_solve_k(a, x, b, 1);
    break;
  case 2:
    band_solve_k(a, x, b, 2);
    break;
  case 3:
    band_solve_k(a, x, b, 3);
    break;
  default:
    band_solve_k(a, x, b, a->k);
  }
}

/* ------------------------------------------------------------------ */
/* The SUNLinearSolver                                                  */
/* ------------------------------------------------------------------ */

static SUNLinearSolver_Type abd_gettype(SUNLinearSolver LS) {
  (void)LS;
  return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID abd_getid(SUNLinearSolver LS) {
  (void)LS;
  return SUNLINEARSOLVER_CUSTOM;
}

static int abd_initialize(SUNLinearSolver LS) {
  abd *a = CONTENT(LS);
  a->last_flag = SUNLS_SUCCESS;
  if (a->fb && a->mode != MRT_ABD_ONLY && a->fb->ops->initialize)
    return a->fb->ops->initialize(a->fb);
  return SUNLS_SUCCESS;
}

static int use_fallback(SUNLinearSolver LS, SUNMatrix A) {
  abd *a = CONTENT(LS);
  if (!a->fb || a->mode == MRT_ABD_ONLY) {
    a->active = 0;
    return a->last_flag = SUNLS_PACKAGE_FAIL_REC;
  }
  a->active = 2;
  return a->last_flag = SUNLinSolSetup(a->fb, A);
}

static int abd_setup(SUNLinearSolver LS, SUNMatrix A) {
  abd *a = CONTENT(LS);
  sunindextype nx;
  const int64_t *rp, *ci;
  a->active = 0;
  if (a->mode == MRT_ABD_OFF || SUNMatGetID(A) != SUNMATRIX_SPARSE ||
      SM_SPARSETYPE_S(A) != CSR_MAT || SM_ROWS_S(A) != SM_COLUMNS_S(A))
    return use_fallback(LS, A);
  nx = SM_ROWS_S(A);
  rp = SM_INDEXPTRS_S(A);
  ci = SM_INDEXVALS_S(A);
  if (!a->rp || nx != a->nx || rp[nx] != a->nnz ||
      memcmp(rp, a->rp, sizeof(int64_t) * ((size_t)nx + 1)) != 0 ||
      memcmp(ci, a->ci, sizeof(int64_t) * (size_t)rp[nx]) != 0) {
    if (analyse(a, nx, rp, ci)) {
      a->nx = 0;
      return a->last_flag = SUNLS_MEM_FAIL;
    }
  }
  /* numbers the band block could not take once (a tiny pivot, a huge
   * Schur complement) keep this pattern with the fallback */
  if (!a->fits || a->rejected)
    return use_fallback(LS, A);
  if (factor(a, SM_DATA_S(A))) {
    a->rejected = 1;
    return use_fallback(LS, A);
  }
  a->active = 1;
  return a->last_flag = SUNLS_SUCCESS;
}

static int abd_solve(SUNLinearSolver LS, SUNMatrix A, N_Vector x, N_Vector b,
                     realtype tol) {
  abd *a = CONTENT(LS);
  if (a->active == 2)
    return a->last_flag = SUNLinSolSolve(a->fb, A, x, b, tol);
  if (a->active != 1 || N_VGetLength(b) != a->nx ||
      N_VGetLength(x) != a->nx)
    return a->last_flag = SUNLS_PACKAGE_FAIL_UNREC;
  band_solve(a, N_VGetArrayPointer(x), N_VGetArrayPointer(b));
  return a->last_flag = SUNLS_SUCCESS;
}

static sunindextype abd_lastflag(SUNLinearSolver LS) {
  return CONTENT(LS)->last_flag;
}

static int abd_space(SUNLinearSolver LS, long *lrw, long *liw) {
  abd *a = CONTENT(LS);
  *lrw = (long)(a->cap_U + 2 * (size_t)a->cap_nx);
  *liw = (long)(9 * (size_t)a->cap_nx + 2 * (size_t)a->cap_nnz);
  return SUNLS_SUCCESS;
}

static int abd_free(SUNLinearSolver LS) {
  abd *a;
  if (!LS)
    return SUNLS_SUCCESS;
  a = CONTENT(LS);
  if (a) {
    free(a->rp);
    free(a->ci);
    free(a->perm);
    free(a->pos);
    free(a->lo);
    free(a->hi);
    free(a->iwork);
    free(a->seen);
    free(a->U);
    free(a->dst);
    free(a->rend);
    free(a->piv);
    free(a->ilast);
    free(a->wv);
    free(a);
    LS->content = NULL;
  }
  SUNLinSolFreeEmpty(LS);
  return SUNLS_SUCCESS;
}

SUNLinearSolver mrt_abd_new(SUNContext ctx, SUNLinearSolver fallback,
                            int mode) {
  SUNLinearSolver LS = SUNLinSolNewEmpty(ctx);
  abd *a;
  if (!LS)
    return NULL;
  a = calloc(1, sizeof *a);
  if (!a) {
    SUNLinSolFreeEmpty(LS);
    return NULL;
  }
  a->fb = fallback;
  a->mode = mode;
  LS->content = a;
  LS->ops->gettype = abd_gettype;
  LS->ops->getid = abd_getid;
  LS->ops->initialize = abd_initialize;
  LS->ops->setup = abd_setup;
  LS->ops->solve = abd_solve;
  LS->ops->lastflag = abd_lastflag;
  LS->ops->space = abd_space;
  LS->ops->free = abd_free;
  return LS;
}

int mrt_abd_active(SUNLinearSolver LS) { return CONTENT(LS)->active; }

void mrt_abd_forget(SUNLinearSolver LS) { CONTENT(LS)->active = 0; }

int mrt_abd_det_sign(SUNLinearSolver LS) {
  const abd *a = CONTENT(LS);
  return a->active == 1 ? a->sign : 0;
}

int mrt_abd_fits(SUNLinearSolver LS, int *nb, int *k, int *kl, int *ku) {
  const abd *a = CONTENT(LS);
  if (nb)
    *nb = (int)a->nb;
  if (k)
    *k = (int)a->k;
  if (kl)
    *kl = (int)a->kl;
  if (ku)
    *ku = (int)a->ku;
  return a->fits;
}

long mrt_abd_allocs(SUNLinearSolver LS) { return CONTENT(LS)->allocs; }

double mrt_abd_growth(SUNLinearSolver LS) { return CONTENT(LS)->growth; }
