/* The crack elements' common case, vectorized: blocks of CRACK_LANES
 * elements that have never been damaged, every point on the pre-peak
 * branch of the cohesive law (crack.c has the law in full). Almost every
 * element of a run is in this state on almost every step, so this is where
 * the crack phase spends its time.
 *
 * The lanes are written so that gcc vectorizes the whole element: the 18
 * node coordinates are gathered lane by lane into structure-of-arrays,
 * branches become selects, and the one divide (the shear strength raised by
 * compression) is done in every lane. A lane whose element is damaged, or
 * one of whose points reaches a peak this step, is reported back and taken
 * by the scalar path, which computes the same law with damage. Both paths
 * are pure functions of the state, and blocks are fixed by element index,
 * so the result is the same bits for any thread count.
 */
#include <math.h>

#include "sim_internal.h"

/* with_offset: adaptive insertion's elements carry a separation offset in
 * their own frame (crack_insertion.c); a constant, so that initial
 * insertion's kernel has none of that work. */
static inline __attribute__((always_inline)) int block_kernel(const fdem_sim *s, const int64_t *idx, int nl,
                                                              double *restrict out, double *restrict energy,
                                                              const int with_offset)
{
  enum { L = CRACK_LANES };
  double d[9][L], u[3][L], v[3][L], off[3][L];
  double k[L], f_t[L], coh[L], tan_phi[L], o_p[L], inv_o_p[L], s_p0[L], inv_s_p0[L], two_over_k[L], A[L];
  const double *x = s->x, *y = s->y, *z = s->z;
  for (int l = 0; l < L; l++) {
    int64_t c = idx[l < nl ? l : nl - 1]; /* pad with the last element; its lanes are discarded */
    for (int i = 0; i < 3; i++) off[i][l] = with_offset ? s->ins.offset[3 * c + i] : 0;
    const int64_t(*nd)[3] = s->model->cracks[c].node;
    double pa[3][3], pb[3][3];
    for (int j = 0; j < 3; j++) {
      int64_t a = nd[0][j], b = nd[1][j];
      pa[j][0] = x[a], pa[j][1] = y[a], pa[j][2] = z[a];
      pb[j][0] = x[b], pb[j][1] = y[b], pb[j][2] = z[b];
    }
    for (int j = 0; j < 3; j++)
      for (int dim = 0; dim < 3; dim++) d[3 * j + dim][l] = pb[j][dim] - pa[j][dim];
    for (int dim = 0; dim < 3; dim++) {
      u[dim][l] = 0.5 * (pa[1][dim] + pb[1][dim] - pa[0][dim] - pb[0][dim]);
      v[dim][l] = 0.5 * (pa[2][dim] + pb[2][dim] - pa[0][dim] - pb[0][dim]);
    }
    if ((!with_offset || !s->ins.adaptive) && c + L < s->n_cracks) { /* the next block's nodes (initial insertion: the next indices) */
      const int64_t(*nx)[3] = s->model->cracks[c + L].node;
      for (int j = 0; j < 6; j++) {
        int64_t p = nx[j / 3][j % 3];
        __builtin_prefetch(&x[p]), __builtin_prefetch(&y[p]), __builtin_prefetch(&z[p]);
      }
    }
    const crack_params *cp = &s->crack_par[c];
    k[l] = cp->k, f_t[l] = cp->f_t, coh[l] = cp->c, tan_phi[l] = cp->tan_phi, o_p[l] = cp->o_p;
    inv_o_p[l] = cp->inv_o_p, s_p0[l] = cp->s_p0, inv_s_p0[l] = cp->inv_s_p0, two_over_k[l] = cp->two_over_k;
    A[l] = s->crack_area0[c];
  }
  double f[9][L], en[L];
  double peak[L]; /* 1: a point reached a peak (a double, so that every lane is the same width) */
#pragma omp simd
  for (int l = 0; l < L; l++) {
    double n0 = u[1][l] * v[2][l] - u[2][l] * v[1][l], n1 = u[2][l] * v[0][l] - u[0][l] * v[2][l],
           n2 = u[0][l] * v[1][l] - u[1][l] * v[0][l];
    double inv_ln = 1.0 / sqrt(n0 * n0 + n1 * n1 + n2 * n2);
    n0 *= inv_ln, n1 *= inv_ln, n2 *= inv_ln;
    double ox = 0, oy = 0, oz = 0; /* the offset o n + s1 e1 + s2 e2, e1 along u, e2 = n x e1 */
    if (with_offset) {
      double iu = 1.0 / sqrt(u[0][l] * u[0][l] + u[1][l] * u[1][l] + u[2][l] * u[2][l]);
      double a0 = u[0][l] * iu, a1 = u[1][l] * iu, a2 = u[2][l] * iu;
      double b0 = n1 * a2 - n2 * a1, b1 = n2 * a0 - n0 * a2, b2 = n0 * a1 - n1 * a0;
      ox = off[0][l] * n0 + off[1][l] * a0 + off[2][l] * b0;
      oy = off[0][l] * n1 + off[1][l] * a1 + off[2][l] * b1;
      oz = off[0][l] * n2 + off[1][l] * a2 + off[2][l] * b2;
    }
    double fl[9] = {0}, e = 0;
    double over = 0;
#pragma GCC unroll 7
    for (int q = 0; q < 7; q++) {
      const double *g = crack_gauss7[q];
      double dx = g[0] * d[0][l] + g[1] * d[3][l] + g[2] * d[6][l];
      double dy = g[0] * d[1][l] + g[1] * d[4][l] + g[2] * d[7][l];
      double dz = g[0] * d[2][l] + g[1] * d[5][l] + g[2] * d[8][l];
      if (with_offset) dx += ox, dy += oy, dz += oz;
      double o = dx * n0 + dy * n1 + dz * n2;
      double sx = dx - o * n0, sy = dy - o * n1, sz = dz - o * n2;
      double sl = sqrt(sx * sx + sy * sy + sz * sz);
      /* Normal branch: compression penalty below zero opening, the pre-peak curve above. */
      double xo = o * inv_o_p[l];
      double sigma = o < 0 ? k[l] * o : (2 * xo - xo * xo) * f_t[l];
      double stored = o < 0 ? 0.5 * k[l] * o * o : f_t[l] * o_p[l] * (xo * xo - xo * xo * xo * (1.0 / 3));
      /* Shear strength, raised by compression (f_s = c + sigma_c tan phi). */
      double sigma_c = o < 0 ? -k[l] * o : 0;
      double f_s = coh[l] + sigma_c * tan_phi[l];
      /* every lane: selects, not branches; c = 0 and phi = 0 is frictionless (tau = 0) */
      double s_pc = f_s * two_over_k[l], inv_s_pc = s_pc > 0 ? 1.0 / s_pc : 0.0;
      double s_p = o < 0 ? s_pc : s_p0[l];
      double inv_s_p = o < 0 ? inv_s_pc : inv_s_p0[l];
      double yq = sl * inv_s_p;
      double tau_per_slip = (2 - yq) * f_s * inv_s_p;
      stored += f_s * s_p * (yq * yq - yq * yq * yq * (1.0 / 3));
      over = o > o_p[l] || sl > s_p ? 1.0 : over;
      double w = g[3] * A[l];
      e += w * stored;
      double tx = sigma * n0 + tau_per_slip * sx, ty = sigma * n1 + tau_per_slip * sy,
             tz = sigma * n2 + tau_per_slip * sz;
#pragma GCC unroll 3
      for (int j = 0; j < 3; j++) {
        fl[3 * j] += w * g[j] * tx;
        fl[3 * j + 1] += w * g[j] * ty;
        fl[3 * j + 2] += w * g[j] * tz;
      }
    }
    for (int i = 0; i < 9; i++) f[i][l] = fl[i];
    en[l] = e;
    peak[l] = over;
  }
  int scalar = 0;
  for (int l = 0; l < nl; l++) {
    scalar |= (peak[l] != 0) << l;
    /* side 0 is pulled toward side 1 */
    for (int i = 0; i < 9; i++) out[18 * l + i] = f[i][l], out[18 * l + 9 + i] = -f[i][l];
    energy[l] = en[l];
  }
  return scalar;
}

int crack_block_intact(const fdem_sim *s, const int64_t *idx, int nl, double *restrict out, double *restrict energy)
{
  return s->ins.offset ? block_kernel(s, idx, nl, out, energy, 1) : block_kernel(s, idx, nl, out, energy, 0);
}
