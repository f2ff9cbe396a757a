/* The Riccati recursion of the iLQR backward pass, in loops over dense blocks.
 *
 * potgame's "loops" variant of the ALTRO backward pass (riccati.py, ilqr.py):
 * CasADi generates the stage expansions (gradients, Hessian blocks and
 * dynamics Jacobians of every stage, independent of each other) and this
 * file runs the recursion over them.  Unrolled into scalar code, the
 * recursion of 16 unicycles is ~175k straight-line instructions per stage,
 * more than any instruction cache holds; as loops over contiguous columns the
 * compiler vectorises it and one stage's data (a few 48 x 48 blocks) stays in
 * the L1 data cache.
 *
 * Every matrix is column-major (CasADi's and Fortran's layout).  Per stage
 * k = T-1 .. 0, with V = V_{k+1} (nx x nx, symmetric) and v = v_{k+1} (nx):
 *
 *   Qx  = gx + A' v            Qu  = gu + B' v
 *   Qxx = Hxx + A' V A         Quu = sym(Huu + B' V B)      Qux = Hux + B' V A
 *   Quu + rho I = L L'         [y Y] = L^-1 [Qu Qux]
 *   v_k = Qx - Y' y            V_k = Qxx - Y' Y   (upper triangle, mirrored)
 *   d = -L'^-1 y               dV += (-|y|^2, d' Quu d)    pmin = min pivot
 *
 * the quantities of the unrolled variant (ilqr._riccati_step); the two agree
 * to rounding (test_altro_riccati compares them).  A and B arrive as their
 * nonzeros in CasADi's compressed-column layout (colind, row), the same
 * pattern at every stage; the products with them are sums of columns.
 */
#include <math.h>
#include <string.h>

/* four doubles, unaligned, aliasing double: what one AVX register holds */
typedef double v4d __attribute__((vector_size(32), aligned(8), may_alias));

typedef struct {
  int T, nx, nu;
  const int *a_colind, *a_row;   /* A: nx x nx, nnz a_colind[nx] */
  const int *b_colind, *b_row;   /* B: nx x nu, nnz b_colind[nu] */
} potgame_riccati_dims;

/* Doubles of work memory potgame_riccati needs. */
long potgame_riccati_work(int nx, int nu) {
  return 4L * nx * nx + 3L * nx * nu + 2L * nx + 2L * nu * nu + 4L * nu;
}

/* out = g + S' v: S (n x ncol) as sparse columns (nz, colind, row), v (n), out (ncol) */
static void add_sparse_transpose_times(const double *g, const double *nz, const int *colind,
                                       const int *row, int ncol, const double *v,
                                       double *out) {
  int j, p;
  for (j = 0; j < ncol; ++j) {
    double s = g[j];
    for (p = colind[j]; p < colind[j + 1]; ++p) s += nz[p] * v[row[p]];
    out[j] = s;
  }
}

/* out += D S: D (m x n) dense, S (n x ncol) as sparse columns, out (m x ncol); each
 * output column is a sum of D's columns (contiguous axpys) */
static void add_dense_times_sparse(const double *D, int m, const double *nz,
                                   const int *colind, const int *row, int ncol, double *out) {
  int i, j, p;
  for (j = 0; j < ncol; ++j) {
    double *o = out + (long)j * m;
    for (p = colind[j]; p < colind[j + 1]; ++p) {
      const double a = nz[p], *c = D + (long)row[p] * m;
      for (i = 0; i < m; ++i) o[i] += a * c[i];
    }
  }
}

/* Inputs: anz (nnzA, T), bnz (nnzB, T), gx (nx, T), gu (nu, T), hxx (nx, nx T),
 * huu (nu, nu T), hxu (nx, nu T) = Hux', gT (nx), hT (nx, nx), rho.
 * Outputs: L (nu, nu T), Y (nu, nx T), y (nu, T), dV (2), pmin (1).
 * Returns 0. */
int potgame_riccati(const potgame_riccati_dims *dm, const double *anz, const double *bnz,
                    const double *gx, const double *gu, const double *hxx,
                    const double *huu, const double *hxu, const double *gT,
                    const double *hT, double rho, double *Lout, double *Yout,
                    double *yout, double *dV, double *pmin, double *work) {
  const int T = dm->T, nx = dm->nx, nu = dm->nu;
  const int nnza = dm->a_colind[nx], nnzb = dm->b_colind[nu];
  double *V = work, *Qxx = V + nx * nx, *VA = Qxx + nx * nx, *VAt = VA + nx * nx;
  double *Yt = VAt + nx * nx, *VBt = Yt + nx * nu;
  double *v = VBt + nx * nu, *Qx = v + nx;
  double *VB = Qx + nx, *Quu = VB + nx * nu, *M = Quu + nu * nu;
  double *Qu = M + nu * nu;
  double *z = Qu + nu, *d = z + nu, *t = d + nu;
  double dv0 = 0.0, dv1 = 0.0, pm = INFINITY;
  int i, j, k, p;

  memcpy(V, hT, sizeof(double) * nx * nx);
  memcpy(v, gT, sizeof(double) * nx);
  for (k = T - 1; k >= 0; --k) {
    const double *A = anz + (long)k * nnza, *B = bnz + (long)k * nnzb;
    const double *Hxx = hxx + (long)k * nx * nx, *Huu = huu + (long)k * nu * nu;
    const double *Hxu = hxu + (long)k * nx * nu;
    double *L = Lout + (long)k * nu * nu, *Y = Yout + (long)k * nu * nx, *y = yout + k * nu;

    /* Qx = gx + A' v, Qu = gu + B' v */
    add_sparse_transpose_times(gx + (long)k * nx, A, dm->a_colind, dm->a_row, nx, v, Qx);
    add_sparse_transpose_times(gu + (long)k * nu, B, dm->b_colind, dm->b_row, nu, v, Qu);
    /* VA = V A, VB = V B */
    memset(VA, 0, sizeof(double) * nx * nx);
    add_dense_times_sparse(V, nx, A, dm->a_colind, dm->a_row, nx, VA);
    memset(VB, 0, sizeof(double) * nx * nu);
    add_dense_times_sparse(V, nx, B, dm->b_colind, dm->b_row, nu, VB);
    /* Qxx = Hxx + A' V A = Hxx + (VA)' A and Qux' = Hxu + (VA)' B (V symmetric), as
     * sums of the columns of (VA)'; Quu = Huu + (VB)' B likewise.  Qux is kept as
     * Yt = Qux' (nx x nu): the triangular solve and V's update then run along its
     * contiguous columns. */
    for (j = 0; j < nx; ++j)
      for (i = 0; i < nx; ++i) VAt[(long)i * nx + j] = VA[(long)j * nx + i];
    for (j = 0; j < nu; ++j)
      for (i = 0; i < nx; ++i) VBt[(long)i * nu + j] = VB[(long)j * nx + i];
    memcpy(Qxx, Hxx, sizeof(double) * nx * nx);
    add_dense_times_sparse(VAt, nx, A, dm->a_colind, dm->a_row, nx, Qxx);
    memcpy(Yt, Hxu, sizeof(double) * nx * nu);
    add_dense_times_sparse(VAt, nx, B, dm->b_colind, dm->b_row, nu, Yt);
    memcpy(Quu, Huu, sizeof(double) * nu * nu);
    add_dense_times_sparse(VBt, nu, B, dm->b_colind, dm->b_row, nu, Quu);
    for (j = 0; j < nu; ++j)
      for (i = 0; i < j; ++i) {
        const double s = 0.5 * (Quu[(long)j * nu + i] + Quu[(long)i * nu + j]);
        Quu[(long)j * nu + i] = Quu[(long)i * nu + j] = s;
      }
    /* Cholesky of M = Quu + rho I (lower triangle of L, upper zeros) */
    memcpy(M, Quu, sizeof(double) * nu * nu);
    for (j = 0; j < nu; ++j) M[(long)j * nu + j] += rho;
    memset(L, 0, sizeof(double) * nu * nu);
    for (j = 0; j < nu; ++j) {          /* right-looking: column updates are axpys */
      const double s = M[(long)j * nu + j], ljj = sqrt(fmax(s, 1e-300)), inv = 1.0 / ljj;
      const double *mj = M + (long)j * nu;
      double *lj = L + (long)j * nu;
      pm = fmin(pm, s);
      lj[j] = ljj;
      for (i = j + 1; i < nu; ++i) lj[i] = mj[i] * inv;
      for (p = j + 1; p < nu; ++p) {
        const double l = lj[p];
        double *mp = M + (long)p * nu;
        for (i = p; i < nu; ++i) mp[i] -= lj[i] * l;
      }
    }
    /* [y Y] = L^-1 [Qu Qux], on y and on Yt = Y' column by column */
    memcpy(z, Qu, sizeof(double) * nu);
    for (p = 0; p < nu; ++p) {
      const double *Lp = L + (long)p * nu, inv = 1.0 / Lp[p];
      double *cp = Yt + (long)p * nx;
      z[p] *= inv;
      for (i = 0; i < nx; ++i) cp[i] *= inv;
      for (j = p + 1; j < nu; ++j) {
        const double l = Lp[j];
        double *cj = Yt + (long)j * nx;
        z[j] -= l * z[p];
        for (i = 0; i < nx; ++i) cj[i] -= l * cp[i];
      }
    }
    memcpy(y, z, sizeof(double) * nu);
    for (j = 0; j < nx; ++j)
      for (p = 0; p < nu; ++p) Y[(long)j * nu + p] = Yt[(long)p * nx + j];
    /* v_k = Qx - Y' y */
    memcpy(v, Qx, sizeof(double) * nx);
    for (p = 0; p < nu; ++p) {
      const double w = z[p], *c = Yt + (long)p * nx;
      for (i = 0; i < nx; ++i) v[i] -= c[i] * w;
    }
    /* V_k = Qxx - Y' Y: column j is Qxx(:, j) - sum_p Yt(:, p) Yt(j, p); the upper
     * triangle (i <= j) is kept and mirrored */
    for (j = 0; j < nx; ++j) {
      double *o = V + (long)j * nx;
      const double *q = Qxx + (long)j * nx, *yj = Yt + j;
      for (i = 0; i + 4 <= j + 1 || (i <= j && i + 4 <= nx); i += 4) {
        v4d acc = *(const v4d *)(q + i);
        for (p = 0; p < nu; ++p) acc -= *(const v4d *)(Yt + (long)p * nx + i) * yj[(long)p * nx];
        *(v4d *)(o + i) = acc;
      }
      for (; i <= j; ++i) {
        double s = q[i];
        for (p = 0; p < nu; ++p) s -= Yt[(long)p * nx + i] * yj[(long)p * nx];
        o[i] = s;
      }
    }
    for (j = 0; j < nx; ++j)
      for (i = j + 1; i < nx; ++i) V[(long)j * nx + i] = V[(long)i * nx + j];
    /* d = -L'^-1 y (back substitution), expected-decrease terms */
    for (i = nu - 1; i >= 0; --i) {
      double s = -z[i];
      for (p = i + 1; p < nu; ++p) s -= L[(long)i * nu + p] * d[p];
      d[i] = s / L[(long)i * nu + i];
    }
    for (i = 0; i < nu; ++i) {
      double s = 0.0;
      for (p = 0; p < nu; ++p) s += Quu[(long)p * nu + i] * d[p];
      t[i] = s;
      dv0 -= z[i] * z[i];
    }
    for (i = 0; i < nu; ++i) dv1 += d[i] * t[i];
  }
  dV[0] = dv0;
  dV[1] = dv1;
  pmin[0] = pm;
  return 0;
}
