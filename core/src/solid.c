/* The deformable solid: linear tetrahedra, total Lagrangian, compressible
 * neo-Hookean, with viscous damping and an optional in-situ prestress.
 *
 * Per tet, with Dm = [X1-X0, X2-X0, X3-X0] (reference) and Ds the same of
 * current positions: F = Ds Dm^-1, J = det F, and the first Piola-Kirchhoff
 * stress
 *   P = mu (F - F^-T) + lambda ln(J) F^-T      (neo-Hookean: rotations free)
 *     + J eta D F^-T,  D = sym(Fdot F^-1)       (viscous, Munjiza's eta*D)
 *     + F S0                                     (in-situ stress, rotates with the rock)
 * Corner forces H = -V0 P Dm^-T give corners 1..3; corner 0 balances them.
 * See docs/formulation.md for why each term has this form.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

static void inverse3(const double a[9], double inv[9], double *det)
{
  double c0 = a[4] * a[8] - a[5] * a[7], c1 = a[5] * a[6] - a[3] * a[8], c2 = a[3] * a[7] - a[4] * a[6];
  double d = a[0] * c0 + a[1] * c1 + a[2] * c2;
  *det = d;
  double r = 1.0 / d;
  inv[0] = c0 * r;
  inv[1] = (a[2] * a[7] - a[1] * a[8]) * r;
  inv[2] = (a[1] * a[5] - a[2] * a[4]) * r;
  inv[3] = c1 * r;
  inv[4] = (a[0] * a[8] - a[2] * a[6]) * r;
  inv[5] = (a[2] * a[3] - a[0] * a[5]) * r;
  inv[6] = c2 * r;
  inv[7] = (a[1] * a[6] - a[0] * a[7]) * r;
  inv[8] = (a[0] * a[4] - a[1] * a[3]) * r;
}

static const fdem_material *tet_material(const fdem_sim *s, int64_t t)
{
  int v = s->model->tet_volume[t];
  return fdem_scene_material_for(s->scene, v >= 0 && v < s->model->n_volumes ? s->model->volume_names[v] : NULL);
}

/* Gradients of the four shape functions (reference), g[k][0..2]. */
static void shape_gradients(const double dm_inv[9], double g[4][3])
{
  for (int k = 1; k < 4; k++)
    for (int d = 0; d < 3; d++) g[k][d] = dm_inv[3 * (k - 1) + d];
  for (int d = 0; d < 3; d++) g[0][d] = -(g[1][d] + g[2][d] + g[3][d]);
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* Largest eigenvalue of a symmetric positive semi-definite 3x3 matrix
 * (xx yy zz yz xz xy), from the trigonometric solution of its cubic. */
static double sym3_max_eigenvalue(const double a[6])
{
  double q = (a[0] + a[1] + a[2]) / 3;
  double p1 = a[3] * a[3] + a[4] * a[4] + a[5] * a[5];
  double b0 = a[0] - q, b1 = a[1] - q, b2 = a[2] - q;
  double p2 = b0 * b0 + b1 * b1 + b2 * b2 + 2 * p1;
  if (p2 <= 1e-30 * q * q) return q; /* a multiple of I */
  double p = sqrt(p2 / 6);
  /* det(B) / 2 with B = (A - q I) / p */
  double d = (b0 * (b1 * b2 - a[3] * a[3]) - a[5] * (a[5] * b2 - a[3] * a[4]) + a[4] * (a[5] * a[3] - b1 * a[4])) /
             (2 * p * p * p);
  double phi = acos(fmax(-1.0, fmin(1.0, d))) / 3;
  return q + 2 * p * cos(phi);
}

/* Stable step of one tet with lumped corner masses rho V / 4, from a bound
 * on its largest frequency that holds for any shape: for a displacement u
 * of the corners, G = sum_a u_a g_a^T and
 *   u^T K u = V (lambda (tr G)^2 + 2 mu |sym G|^2) <= V (3 lambda + 2 mu) |G|^2
 *          <= V (3 lambda + 2 mu) lambda_max(sum_a g_a g_a^T) |u|^2,
 * so omega^2 <= 4 (3 lambda + 2 mu) lambda_max(sum g_a g_a^T) / rho and
 * dt = 2 / omega. The bound is attained by the regular tet's breathing mode
 * (0.658 altitude / c_p at nu = 0.27, 0.5 as nu -> 0.5), and an assembled
 * mesh's frequencies are below its elements' (docs/formulation.md). */
static double tet_stable_step(const double g[4][3], double lambda, double mu, double rho)
{
  double a[6] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 4; k++) {
    a[0] += g[k][0] * g[k][0], a[1] += g[k][1] * g[k][1], a[2] += g[k][2] * g[k][2];
    a[3] += g[k][1] * g[k][2], a[4] += g[k][0] * g[k][2], a[5] += g[k][0] * g[k][1];
  }
  double omega2 = 4 * (3 * lambda + 2 * mu) * sym3_max_eigenvalue(a) / rho;
  return 2 / sqrt(omega2);
}

static fdem_status tet_setup(fdem_sim *s, int64_t t, fdem_error *err)
{
  const fdem_model *m = s->model;
  const int64_t *n = &m->tet[4 * t];
  double X[4][3];
  for (int k = 0; k < 4; k++) X[k][0] = m->x0[n[k]], X[k][1] = m->y0[n[k]], X[k][2] = m->z0[n[k]];
  double dm[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) dm[3 * r + c] = X[c + 1][r] - X[0][r];
  double det, *inv = &s->tc.dm_inv[9 * t];
  inverse3(dm, inv, &det);
  if (!(det > 0))
    return fdem_fail(err, FDEM_ERR_TOPOLOGY, "tetrahedron %lld has non-positive reference volume", (long long)t);
  double V = det / 6;
  s->tc.volume0[t] = V;

  const fdem_material *mat = tet_material(s, t);
  double E = mat->youngs_modulus, nu = mat->poissons_ratio, rho = mat->density;
  s->tc.mu[t] = E / (2 * (1 + nu));
  s->tc.lambda[t] = E * nu / ((1 + nu) * (1 - 2 * nu));

  double g[4][3], gsum = 0, edge = 0;
  shape_gradients(inv, g);
  for (int k = 0; k < 4; k++) gsum += norm3(g[k]);
  s->tc.dt_element[t] = tet_stable_step(g, s->tc.lambda[t], s->tc.mu[t], rho);
  for (int a = 0; a < 4; a++)
    for (int b = a + 1; b < 4; b++) {
      double e[3] = {X[a][0] - X[b][0], X[a][1] - X[b][1], X[a][2] - X[b][2]};
      edge += norm3(e) / 6;
    }
  /* eta given directly (Pa s), or as a fraction of Munjiza's element-scale
   * critical value 2 h sqrt(E rho) with h the mean edge. */
  s->tc.eta[t] = mat->damping_ratio >= 0 ? mat->damping_ratio * 2 * edge * sqrt(E * rho) : mat->damping_coefficient;

  for (int k = 0; k < 4; k++) {
    s->mass[n[k]] += rho * V / 4;
    /* Row bound of the viscous operator: C_kj = V eta [(g_k.g_j) I + g_j g_k^T] / 2,
     * |C_kj| <= V eta |g_k| |g_j|. Summed over j it bounds the row, which makes the
     * semi-implicit update unconditionally stable (docs/formulation.md). The 10%
     * margin covers the change of the gradients with deformation. */
    s->damp_diag[n[k]] += 1.1 * V * s->tc.eta[t] * norm3(g[k]) * gsum;
  }
  return FDEM_OK;
}

/* Node -> slot entries, in increasing corner order (the fixed summation
 * order). Corner i < 4T is tet corner i; corner 4T + 6c + 3 side + k is
 * vertex k of crack element c on that side. */
static fdem_status build_gather(fdem_sim *s, fdem_error *err)
{
  const fdem_model *m = s->model;
  int64_t nn = s->n_nodes, nt4 = 4 * s->n_tets, nc = nt4 + 6 * m->n_cracks;
  /* 32-bit entries keep the node pass's reads small; the scene limits keep
   * meshes far below this. */
  if (nc >= (int64_t)1 << 30)
    return fdem_fail(err, FDEM_ERR_INVALID_SCENE, "mesh too large: %lld tet corners and crack vertices (limit 2^30)",
                     (long long)nc);
  s->corner_start = calloc((size_t)nn + 1, sizeof *s->corner_start);
  s->corner_list = malloc((size_t)(nc > 0 ? nc : 1) * sizeof *s->corner_list);
  if (!s->corner_start || !s->corner_list) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (gather lists)");
#define CORNER_NODE(i) ((i) < nt4 ? m->tet[i] : m->cracks[((i) - nt4) / 6].node[((i) - nt4) % 6 / 3][((i) - nt4) % 3])
#define CORNER_ENTRY(i) ((i) < nt4 ? (i) << 1 : (nt4 + 3 * (((i) - nt4) / 6) + ((i) - nt4) % 3) << 1 | ((i) - nt4) % 6 / 3)
  for (int64_t c = 0; c < nc; c++) s->corner_start[CORNER_NODE(c) + 1]++;
  for (int64_t n = 0; n < nn; n++) s->corner_start[n + 1] += s->corner_start[n];
  int32_t *fill = malloc((size_t)(nn > 0 ? nn : 1) * sizeof *fill);
  if (!fill) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (gather lists)");
  memcpy(fill, s->corner_start, (size_t)nn * sizeof *fill);
  for (int64_t c = 0; c < nc; c++) s->corner_list[fill[CORNER_NODE(c)]++] = (int32_t)CORNER_ENTRY(c);
#undef CORNER_NODE
#undef CORNER_ENTRY
  free(fill);
  return FDEM_OK;
}

static void set_prestress(fdem_sim *s)
{
  const fdem_scene *sc = s->scene;
  if (!sc->has_in_situ_stress) return;
  /* sigma = sum_i s_i d_i d_i^T */
  double S[3][3] = {{0}};
  for (int i = 0; i < 3; i++)
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++)
        S[a][b] += sc->in_situ_principal[i] * sc->in_situ_directions[i][a] * sc->in_situ_directions[i][b];
  double *p = s->tc.prestress;
  p[0] = S[0][0], p[1] = S[1][1], p[2] = S[2][2], p[3] = S[1][2], p[4] = S[0][2], p[5] = S[0][1];
  s->tc.has_prestress = 1;
}

fdem_status solid_init(fdem_sim *s, fdem_error *err)
{
  int64_t nt = s->n_tets;
  tet_constants *tc = &s->tc;
  tc->dm_inv = malloc((size_t)nt * 9 * sizeof(double));
  tc->volume0 = malloc((size_t)nt * sizeof(double));
  tc->mu = malloc((size_t)nt * sizeof(double));
  tc->lambda = malloc((size_t)nt * sizeof(double));
  tc->eta = malloc((size_t)nt * sizeof(double));
  tc->dt_element = malloc((size_t)nt * sizeof(double));
  s->corner_force = calloc((size_t)(nt * 12 + s->model->n_cracks * 9 + 1), sizeof(double)); /* + 1: the gather reads 4 */
  s->tet_energy = malloc((size_t)nt * sizeof(double));
  s->tet_power = malloc((size_t)nt * sizeof(double));
  s->tet_node = malloc((size_t)(nt > 0 ? 4 * nt : 1) * sizeof(int32_t));
  if (!s->tet_node || !tc->dm_inv || !tc->volume0 || !tc->mu || !tc->lambda || !tc->eta || !tc->dt_element ||
      !s->corner_force || !s->tet_energy || !s->tet_power)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld tetrahedra", (long long)nt);
  for (int64_t t = 0; t < nt; t++) {
    fdem_status st = tet_setup(s, t, err);
    if (st != FDEM_OK) return st;
  }
  set_prestress(s);
  for (int64_t i = 0; i < 4 * nt; i++) s->tet_node[i] = (int32_t)s->model->tet[i]; /* < 2^30: build_gather checks */
  return build_gather(s, err);
}

/* The element kernel, on blocks of TET_LANES tets written lane by lane so
 * that the compiler vectorizes it. Everything a tet needs is read; its 12
 * corner forces, strain energy and viscous power are written to its own
 * slots. Energy invariants come from H = F - I so that the energy of a small
 * strain is not lost to cancellation: J - 1 = tr H + I2(H) + det H,
 * ln J = log1p(J - 1), I1 - 3 = 2 tr H + |H|^2. ln J comes from a series
 * that vectorizes (tet_block), the library's log1p only for large strains.
 * Returns a bit mask of the lanes whose tet is inverted (J <= 0). TET_LANES:
 * sim_internal.h. */

/* Stress, energy, viscous power and the 12 corner forces (h[3 k + r]: corner
 * k, component r) of a block, from F, its rate and inverse, J and ln J. */
static inline __attribute__((always_inline)) void
stress_stage(const double F[9][TET_LANES], const double Fd[9][TET_LANES], const double Fi[9][TET_LANES],
             const double inv[9][TET_LANES], const double J[TET_LANES], const double trH[TET_LANES],
             const double HH[TET_LANES], const double lnJ[TET_LANES], const double mu[TET_LANES],
             const double lam[TET_LANES], const double eta[TET_LANES], const double V[TET_LANES], const double S0[9],
             const int pre, double h[12][TET_LANES], double *restrict energy, double *restrict power)
{
  static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
#pragma omp simd
  for (int l = 0; l < TET_LANES; l++) {
    double P[9];
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++)
        P[3 * r + c] = mu[l] * (F[3 * r + c][l] - Fi[3 * c + r][l]) + lam[l] * lnJ[l] * Fi[3 * c + r][l];
    double L[9], D[9], dd = 0;
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++)
        L[3 * r + c] = Fd[3 * r][l] * Fi[c][l] + Fd[3 * r + 1][l] * Fi[3 + c][l] + Fd[3 * r + 2][l] * Fi[6 + c][l];
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) D[3 * r + c] = 0.5 * (L[3 * r + c] + L[3 * c + r]);
    double je = J[l] * eta[l]; /* J eta D F^-T: the Cauchy stress eta D pulled back (objective) */
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++)
        P[3 * r + c] += je * (D[3 * r] * Fi[3 * c][l] + D[3 * r + 1] * Fi[3 * c + 1][l] + D[3 * r + 2] * Fi[3 * c + 2][l]);
    for (int i = 0; i < 9; i++) dd += D[i] * D[i];
    double W = mu[l] * (trH[l] + 0.5 * HH[l] - lnJ[l]) + 0.5 * lam[l] * lnJ[l] * lnJ[l];
    if (pre) {
      for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
          P[3 * r + c] += F[3 * r][l] * S0[c] + F[3 * r + 1][l] * S0[3 + c] + F[3 * r + 2][l] * S0[6 + c];
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
          double Hab = F[3 * a + b][l] - I3[3 * a + b], Hba = F[3 * b + a][l] - I3[3 * a + b];
          double HtH = (F[a][l] - I3[a]) * (F[b][l] - I3[b]) + (F[3 + a][l] - I3[3 + a]) * (F[3 + b][l] - I3[3 + b]) +
                       (F[6 + a][l] - I3[6 + a]) * (F[6 + b][l] - I3[6 + b]);
          W += 0.5 * S0[3 * a + b] * (Hab + Hba + HtH);
        }
    }
    energy[l] = V[l] * W;
    power[l] = V[l] * je * dd;
    double f0[3] = {0, 0, 0};
    for (int k = 0; k < 3; k++)
      for (int r = 0; r < 3; r++) {
        double hk = -V[l] * (P[3 * r] * inv[3 * k][l] + P[3 * r + 1] * inv[3 * k + 1][l] + P[3 * r + 2] * inv[3 * k + 2][l]);
        h[3 * (k + 1) + r][l] = hk;
        f0[r] -= hk;
      }
    h[0][l] = f0[0], h[1][l] = f0[1], h[2][l] = f0[2];
  }
}

static int tet_block(const fdem_sim *s, int64_t t0, int nl, double *restrict out, double *restrict energy,
                     double *restrict power)
{
  double ds[9][TET_LANES], dv[9][TET_LANES], inv[9][TET_LANES];
  double mu[TET_LANES], lam[TET_LANES], eta[TET_LANES], V[TET_LANES];
  double S0[9] = {0};
  const int pre = s->tc.has_prestress;
  if (pre) {
    const double *p = s->tc.prestress;
    double v[9] = {p[0], p[5], p[4], p[5], p[1], p[3], p[4], p[3], p[2]};
    memcpy(S0, v, sizeof S0);
  }
  for (int l = 0; l < TET_LANES; l++) {
    int64_t t = t0 + (l < nl ? l : nl - 1); /* pad with the last tet; its lanes are discarded */
    const int32_t *n = &s->tet_node[4 * t];
    for (int c = 0; c < 3; c++) {
      int64_t a = n[c + 1], o = n[0];
      ds[c][l] = s->x[a] - s->x[o], ds[3 + c][l] = s->y[a] - s->y[o], ds[6 + c][l] = s->z[a] - s->z[o];
      dv[c][l] = s->vx[a] - s->vx[o], dv[3 + c][l] = s->vy[a] - s->vy[o], dv[6 + c][l] = s->vz[a] - s->vz[o];
    }
    for (int i = 0; i < 9; i++) inv[i][l] = s->tc.dm_inv[9 * t + i];
    mu[l] = s->tc.mu[t], lam[l] = s->tc.lambda[t], eta[l] = s->tc.eta[t], V[l] = s->tc.volume0[t];
  }
  double F[9][TET_LANES], Fd[9][TET_LANES], Fi[9][TET_LANES], J[TET_LANES], j1[TET_LANES], trH[TET_LANES],
      HH[TET_LANES], lnJ[TET_LANES];
#pragma omp simd
  for (int l = 0; l < TET_LANES; l++) {
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) {
        F[3 * r + c][l] = ds[3 * r][l] * inv[c][l] + ds[3 * r + 1][l] * inv[3 + c][l] + ds[3 * r + 2][l] * inv[6 + c][l];
        Fd[3 * r + c][l] = dv[3 * r][l] * inv[c][l] + dv[3 * r + 1][l] * inv[3 + c][l] + dv[3 * r + 2][l] * inv[6 + c][l];
      }
    double a0 = F[0][l], a1 = F[1][l], a2 = F[2][l], a3 = F[3][l], a4 = F[4][l], a5 = F[5][l], a6 = F[6][l],
           a7 = F[7][l], a8 = F[8][l];
    double c0 = a4 * a8 - a5 * a7, c1 = a5 * a6 - a3 * a8, c2 = a3 * a7 - a4 * a6;
    double d = a0 * c0 + a1 * c1 + a2 * c2;
    double rr = 1.0 / d;
    J[l] = d;
    Fi[0][l] = c0 * rr;
    Fi[1][l] = (a2 * a7 - a1 * a8) * rr;
    Fi[2][l] = (a1 * a5 - a2 * a4) * rr;
    Fi[3][l] = c1 * rr;
    Fi[4][l] = (a0 * a8 - a2 * a6) * rr;
    Fi[5][l] = (a2 * a3 - a0 * a5) * rr;
    Fi[6][l] = c2 * rr;
    Fi[7][l] = (a1 * a6 - a0 * a7) * rr;
    Fi[8][l] = (a0 * a4 - a1 * a3) * rr;
    double Hm[9];
    for (int i = 0; i < 9; i++) Hm[i] = F[i][l] - (i % 4 == 0);
    double tr = Hm[0] + Hm[4] + Hm[8], hh = 0, hht = 0;
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) hh += Hm[3 * r + c] * Hm[3 * r + c], hht += Hm[3 * r + c] * Hm[3 * c + r];
    double I2 = 0.5 * (tr * tr - hht);
    double detH = Hm[0] * (Hm[4] * Hm[8] - Hm[5] * Hm[7]) - Hm[1] * (Hm[3] * Hm[8] - Hm[5] * Hm[6]) +
                  Hm[2] * (Hm[3] * Hm[7] - Hm[4] * Hm[6]);
    trH[l] = tr, HH[l] = hh;
    j1[l] = tr + I2 + detH;
  }
  /* ln J = log1p(j1) = 2 artanh(u), u = j1 / (2 + j1): the odd series to
   * u^13 is exact in double for |j1| <= 0.1 (the next term is below 1e-19
   * of the sum), and vectorizes; larger strains take the library call. */
  int bad = 0, wide = 0;
#pragma omp simd
  for (int l = 0; l < TET_LANES; l++) {
    double u = j1[l] / (2 + j1[l]), u2 = u * u;
    double p = 1.0 / 13;
    p = 1.0 / 11 + u2 * p, p = 1.0 / 9 + u2 * p, p = 1.0 / 7 + u2 * p;
    p = 1.0 / 5 + u2 * p, p = 1.0 / 3 + u2 * p, p = 1.0 + u2 * p;
    lnJ[l] = 2 * u * p;
  }
  for (int l = 0; l < TET_LANES; l++) {
    bad |= (l < nl && !(J[l] > 0)) << l;
    wide |= !(fabs(j1[l]) <= 0.1) << l;
  }
  if (wide)
    for (int l = 0; l < TET_LANES; l++)
      if (wide >> l & 1) lnJ[l] = J[l] > 0 ? log1p(j1[l]) : 0;
  /* Two copies of the stress stage, so that neither has a branch inside. */
  double h[12][TET_LANES];
  if (pre)
    stress_stage(F, Fd, Fi, inv, J, trH, HH, lnJ, mu, lam, eta, V, S0, 1, h, energy, power);
  else
    stress_stage(F, Fd, Fi, inv, J, trH, HH, lnJ, mu, lam, eta, V, S0, 0, h, energy, power);
  for (int l = 0; l < TET_LANES; l++)
    for (int i = 0; i < 12; i++) out[12 * l + i] = h[i][l];
  return bad;
}

int64_t solid_forces(fdem_sim *s)
{
  const int64_t nt = s->n_tets;
  return solid_forces_lanes(s, 0, s->rank ? s->rank->n_lanes : (nt + TET_LANES - 1) / TET_LANES);
}

/* Each tet writes only its own corner slots and energies, so the lanes may
 * be computed in any order and in parts: the same bits. */
int64_t solid_forces_lanes(fdem_sim *s, int64_t i0, int64_t i1)
{
  int64_t first_bad = INT64_MAX;
  /* Over MPI ranks, the lane blocks with a local tet; a lane's other tets
   * may read stale positions: only a local tet is inverted. */
  const rank_plan *rp = s->rank;
  const int64_t nt = s->n_tets;
#pragma omp parallel for schedule(static) reduction(min : first_bad)
  for (int64_t i = i0; i < i1; i++) {
    int64_t b = rp ? rp->lanes[i] : i, t0 = b * TET_LANES;
    int nl = (int)(nt - t0 < TET_LANES ? nt - t0 : TET_LANES);
    double out[12 * TET_LANES], e[TET_LANES], pw[TET_LANES];
    int bad = tet_block(s, t0, nl, out, e, pw);
    memcpy(&s->corner_force[12 * t0], out, (size_t)(12 * nl) * sizeof(double));
    memcpy(&s->tet_energy[t0], e, (size_t)nl * sizeof(double));
    memcpy(&s->tet_power[t0], pw, (size_t)nl * sizeof(double));
    for (int l = 0; l < nl; l++)
      if (bad >> l & 1 && (!rp || rp->tet_local[t0 + l])) {
        memset(&s->corner_force[12 * (t0 + l)], 0, 12 * sizeof(double));
        s->tet_energy[t0 + l] = s->tet_power[t0 + l] = 0;
        if (t0 + l < first_bad) first_bad = t0 + l;
      }
  }
  return first_bad == INT64_MAX ? -1 : first_bad;
}

void solid_tet_stress(const fdem_sim *s, int64_t t, double sigma[6])
{
  /* Cauchy stress = P F^T / J, from the corner forces' definition. */
  double out[12 * TET_LANES], e[TET_LANES], pw[TET_LANES];
  const int32_t *n = &s->tet_node[4 * t];
  const double *inv = &s->tc.dm_inv[9 * t];
  double F[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      const double *pos = r == 0 ? s->x : r == 1 ? s->y : s->z;
      F[3 * r + c] = 0;
      for (int m = 0; m < 3; m++) F[3 * r + c] += (pos[n[m + 1]] - pos[n[0]]) * inv[3 * m + c];
    }
  double Fi[9], J;
  inverse3(F, Fi, &J);
  tet_block(s, t, 1, out, e, pw);
  /* Recover P from H = -V P Dm^-T: P = -H Dm^T / V, with H's columns the corner forces 1..3. */
  double X[9]; /* Dm */
  double V = s->tc.volume0[t];
  double det_dm;
  inverse3(inv, X, &det_dm);
  double P[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) {
      P[3 * r + c] = 0;
      for (int k = 0; k < 3; k++) P[3 * r + c] -= out[3 * (k + 1) + r] * X[3 * c + k] / V;
    }
  double sg[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) sg[3 * r + c] = (P[3 * r] * F[3 * c] + P[3 * r + 1] * F[3 * c + 1] + P[3 * r + 2] * F[3 * c + 2]) / J;
  sigma[0] = sg[0], sigma[1] = sg[4], sigma[2] = sg[8], sigma[3] = sg[5], sigma[4] = sg[2], sigma[5] = sg[1];
}
