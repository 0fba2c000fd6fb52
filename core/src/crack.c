/* Crack elements: the cohesive bond across every internal face of the
 * breakable region, evaluated at the 7 points of Dunavant's degree-5 rule
 * (seed paper, Figure 1), with the Munjiza / Evans-Marathe softening law.
 *
 * At each point the separation delta of the two faces splits into an opening
 * o (along the current mid-plane normal) and a sliding s. With k = p_f / h:
 *   peak opening  o_p = 2 f_t / k,   peak sliding s_p = 2 f_s / k,
 *   shear strength f_s = c + sigma_c tan(phi) (sigma_c the compressive normal stress),
 *   pre-peak      sigma = (2x - x^2) f_t, x = o / o_p;  tau = (2y - y^2) f_s, y = s / s_p,
 *   compression   sigma = k o (o < 0), never damaged,
 *   damage        D = (o - o_p)/o_t, or (s - s_p)/s_t, or sqrt of both squared when
 *                 both exceed their peaks (mixed mode); the largest D reached is kept,
 *   softening     sigma = z(D) f_t min(1, o / o_env), o_env = o_p + D o_t (the secant
 *                 to the origin below the envelope: unloading keeps the damage),
 *                 and the same for tau with s_env = s_p + D s_t,
 *   z(D)          = [1 - (a+b-1)/(a+b) exp(D (a+cb)/((a+b)(1-a-b)))] [a(1-D) + b(1-D)^c].
 * o_t and s_t are set so that the whole work of separating a point in pure
 * Mode I (II) is G_Ic (G_IIc): 2/3 f o_p + Z f o_t = G with Z = integral of z.
 * A point fails at D >= 1; an element breaks when 4 of its 7 points have
 * failed (more than half, as in the Y code). A failed point, and a broken
 * element, keep only the compression penalty, so the faces do not pass
 * through each other and the hand-over is continuous, plus Coulomb friction:
 * an incremental tangential spring k_t = min(p_t, p_f) / h on the sliding,
 * capped at tan(phi) times the compressive stress (zero when open). Its
 * stored part counts as element energy and its slip as dissipation. Faces
 * that were never bonded touch through contact.c.
 *
 * The work done on each element (trapezoid rule on its own nodal forces)
 * minus the energy it stores is its dissipation; on breaking it is the
 * event's energy. Like tets, an element writes its nodal forces to its own
 * slots, so the result is the same bits on any thread count.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

/* Dunavant (1985) degree 5: barycentric coordinates and weights (sum 1). */
const double crack_gauss7[7][4] = {
    {1.0 / 3, 1.0 / 3, 1.0 / 3, 0.225},
    {0.059715871789770, 0.470142064105115, 0.470142064105115, 0.132394152788506},
    {0.470142064105115, 0.059715871789770, 0.470142064105115, 0.132394152788506},
    {0.470142064105115, 0.470142064105115, 0.059715871789770, 0.132394152788506},
    {0.797426985353087, 0.101286507323456, 0.101286507323456, 0.125939180544827},
    {0.101286507323456, 0.797426985353087, 0.101286507323456, 0.125939180544827},
    {0.101286507323456, 0.101286507323456, 0.797426985353087, 0.125939180544827},
};

#define FAIL_POINTS 4 /* of 7 */

const char *fdem_fracture_mode_name(fdem_fracture_mode m)
{
  static const char *const names[] = {"I", "II", "mixed"};
  return (unsigned)m < 3 ? names[m] : "unknown";
}

/* Evans-Marathe softening curve, z(0) = 1, z(1) = 0. */
static double softening_z(double D)
{
  const double a = 0.63, b = 1.8, c = 6.0;
  if (D >= 1) return 0;
  double q = 1 - D, q2 = q * q, q6 = q2 * q2 * q2;
  return (1 - (a + b - 1) / (a + b) * exp(D * (a + c * b) / ((a + b) * (1 - a - b)))) * (a * q + b * q6);
}

static double softening_integral(void)
{
  const int n = 4000; /* Simpson: exact to ~1e-12 for this smooth curve */
  double sum = softening_z(0) + softening_z(1);
  for (int i = 1; i < n; i++) sum += (i % 2 ? 4 : 2) * softening_z((double)i / n);
  return sum / (3.0 * n);
}

fdem_status crack_init(fdem_sim *s, fdem_error *err)
{
  const fdem_model *m = s->model;
  int64_t nc = s->n_cracks = m->n_cracks;
  if (nc == 0) return FDEM_OK;
  s->crack_par = malloc((size_t)nc * sizeof *s->crack_par);
  s->crack_area0 = malloc((size_t)nc * sizeof(double));
  s->crack_stiffness = malloc((size_t)nc * sizeof(double));
  s->crack_energy = calloc((size_t)nc, sizeof(double));
  s->crack_damage = calloc((size_t)nc * 7, sizeof(double));
  s->crack_point_mode = calloc((size_t)nc * 7, 1);
  s->crack_state = calloc((size_t)nc, 1);
  s->crack_prev_force = calloc((size_t)nc * 18, sizeof(double));
  s->crack_work = calloc((size_t)nc, sizeof(double));
  s->crack_tracking = calloc((size_t)nc, 1);
  s->crack_friction = calloc((size_t)nc * 21, sizeof(double));
  s->events = malloc((size_t)nc * sizeof *s->events);
  if (!s->crack_par || !s->crack_area0 || !s->crack_stiffness || !s->crack_energy || !s->crack_damage ||
      !s->crack_point_mode || !s->crack_state || !s->crack_prev_force || !s->crack_work || !s->crack_tracking ||
      !s->crack_friction ||
      !s->events)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld crack elements", (long long)nc);
  s->softening_integral = softening_integral();
  for (int64_t c = 0; c < nc; c++) {
    const int64_t *nd = m->cracks[c].node[0];
    double p[3][3];
    for (int k = 0; k < 3; k++) p[k][0] = m->x0[nd[k]], p[k][1] = m->y0[nd[k]], p[k][2] = m->z0[nd[k]];
    double u[3], v[3], edge = 0;
    for (int d = 0; d < 3; d++) u[d] = p[1][d] - p[0][d], v[d] = p[2][d] - p[0][d];
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    s->crack_area0[c] = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int a = 0; a < 3; a++) {
      const double *q = p[a], *r = p[(a + 1) % 3];
      edge += sqrt((q[0] - r[0]) * (q[0] - r[0]) + (q[1] - r[1]) * (q[1] - r[1]) + (q[2] - r[2]) * (q[2] - r[2])) / 3;
    }
    /* Crack properties: the material of the element's first side. */
    const fdem_material *mat = &s->scene->material;
    int v0 = m->tet_volume[m->cracks[c].tet[0]];
    if (v0 >= 0 && v0 < m->n_volumes) mat = fdem_scene_material_for(s->scene, m->volume_names[v0]);
    crack_params *cp = &s->crack_par[c];
    cp->k = mat->fracture_penalty / edge;
    cp->f_t = mat->tensile_strength;
    cp->c = mat->cohesion;
    double phi = mat->friction_angle_deg;
    /* Friction spring of failed points: p_t / h, not stiffer than the bond's
     * own penalty, for which the time step is sized (stable_step.c). */
    cp->k_t = fmin(mat->tangential_contact_penalty, mat->fracture_penalty) / edge;
    cp->G_I = mat->mode_I_fracture_energy;
    cp->G_II = mat->mode_II_fracture_energy;
    /* On a joint plane: the joint's own strength where it gives one. */
    int plane = m->cracks[c].initial, j = plane >= 0 ? s->scene->initial_cracks[plane].joint : -1;
    if (j >= 0) {
      const fdem_joint *jt = &s->scene->joints[j];
      if (!isnan(jt->tensile_strength)) cp->f_t = jt->tensile_strength;
      if (!isnan(jt->cohesion)) cp->c = jt->cohesion;
      if (!isnan(jt->mode_I_fracture_energy)) cp->G_I = jt->mode_I_fracture_energy;
      if (!isnan(jt->mode_II_fracture_energy)) cp->G_II = jt->mode_II_fracture_energy;
      if (!isnan(jt->friction_angle_deg)) phi = jt->friction_angle_deg;
    }
    cp->tan_phi = tan(phi * M_PI / 180);
    cp->two_over_k = 2 / cp->k;
    cp->o_p = 2 * cp->f_t / cp->k;
    cp->inv_o_p = 1 / cp->o_p;
    cp->s_p0 = 2 * cp->c / cp->k;
    /* Without cohesion an unloaded point has no shear strength: y = 0, tau = 0. */
    cp->inv_s_p0 = cp->c > 0 ? 1 / cp->s_p0 : 0;
    /* An element larger than h_max = 3 G_Ic p_f / (4 f_t^2) stores more than
     * G_Ic before its peak: it cannot soften with the right energy. It breaks
     * brittly (a short softening of 1% of o_p) and is counted, so that the
     * run can say its mesh is too coarse for the cohesive law there. */
    double pre = 2.0 / 3.0 * cp->f_t * cp->o_p;
    if (cp->G_I > pre) {
      cp->o_t = (cp->G_I - pre) / (s->softening_integral * cp->f_t);
    } else {
      cp->o_t = 0.01 * cp->o_p;
      s->n_cracks_oversized++;
    }
    s->crack_stiffness[c] = cp->k;
    /* An initial crack or an open joint starts broken: every point failed
     * (Mode I), no cohesion left, contact and friction only; not a fracture
     * event. */
    if (m->cracks[c].open) {
      s->crack_state[c] = CRACK_BROKEN;
      s->crack_tracking[c] = 1;
      for (int q = 0; q < 7; q++) s->crack_damage[7 * c + q] = 1, s->crack_point_mode[7 * c + q] = 1;
    }
  }
  return FDEM_OK;
}

/* Traction at one point from the separation, updating its damage. Returns
 * the energy the point stores (per area). */
static double crack_point(const crack_params *cp, double Z, const double n[3], const double delta[3],
                          int failed_or_broken, double *D_max, uint8_t *mode, double t[3])
{
  double o = delta[0] * n[0] + delta[1] * n[1] + delta[2] * n[2];
  double sv[3] = {delta[0] - o * n[0], delta[1] - o * n[1], delta[2] - o * n[2]};
  double sl = sqrt(sv[0] * sv[0] + sv[1] * sv[1] + sv[2] * sv[2]);
  double sigma_c = o < 0 ? -cp->k * o : 0; /* compressive normal stress */
  double sigma = o < 0 ? cp->k * o : 0, tau = 0, stored = o < 0 ? 0.5 * cp->k * o * o : 0;
  double tau_per_slip = -1; /* set where it comes cheaply; else tau / sl below */
  if (!failed_or_broken) {
    /* Divisions only where compression raises the shear strength. */
    double f_s = cp->c, inv_s_p = cp->inv_s_p0, s_p = cp->s_p0;
    if (sigma_c > 0) {
      f_s += sigma_c * cp->tan_phi;
      s_p = f_s * cp->two_over_k;
      inv_s_p = s_p > 0 ? 1.0 / s_p : 0; /* no shear strength at all (c = 0, phi = 0): frictionless */
    }
    double dn = o > cp->o_p ? (o - cp->o_p) / cp->o_t : 0, ds = 0, s_t = 0;
    /* Only a point past a peak (or already damaged) needs the softening
     * lengths and z(D): the common intact point takes the cheap path. */
    if (sl > s_p || *D_max > 0) {
      double pre_s = 2.0 / 3.0 * f_s * s_p;
      s_t = cp->G_II > pre_s ? (cp->G_II - pre_s) / (Z * f_s) : 1e-2 * s_p;
      ds = sl > s_p ? (sl - s_p) / s_t : 0;
    }
    if (dn > 0 || ds > 0) {
      double D_now = dn > 0 && ds > 0 ? sqrt(dn * dn + ds * ds) : fmax(dn, ds);
      if (D_now > *D_max) {
        /* The point's failure mode is the separation that made it fail:
         * Mode I (II) when opening (sliding) gives at least 90% of D^2 at
         * the step D reaches 1, mixed otherwise. Before that the bits only
         * record that damage started. */
        if (D_now >= 1 && *D_max < 1)
          *mode = dn * dn >= 0.9 * D_now * D_now ? 1 : ds * ds >= 0.9 * D_now * D_now ? 2 : 3;
        else if (*D_max < 1)
          *mode |= (uint8_t)((dn > 0 ? 1 : 0) | (ds > 0 ? 2 : 0));
        *D_max = D_now;
      }
    }
    double D = *D_max;
    if (D <= 0) { /* intact: the pre-peak curve, elastic */
      if (o > 0) {
        double x = o * cp->inv_o_p;
        sigma = (2 * x - x * x) * cp->f_t;
        stored = cp->f_t * cp->o_p * (x * x - x * x * x * (1.0 / 3)); /* no divide in the hot path */
      }
      double y = sl * inv_s_p;
      tau = (2 * y - y * y) * f_s;
      tau_per_slip = (2 - y) * f_s * inv_s_p; /* tau / sl without the divide (most points take this path) */
      stored += f_s * s_p * (y * y - y * y * y * (1.0 / 3));
    } else if (D < 1) { /* softened: envelope, or the secant below it */
      double z = softening_z(D);
      if (o > 0) {
        double o_env = cp->o_p + D * cp->o_t;
        sigma = z * cp->f_t * fmin(1.0, o / o_env);
        stored = 0.5 * sigma * o;
      }
      double s_env = s_p + D * s_t;
      tau = z * f_s * fmin(1.0, sl / s_env);
      stored += 0.5 * tau * sl;
    }
  }
  if (tau_per_slip < 0) tau_per_slip = sl > 0 ? tau / sl : 0;
  for (int d = 0; d < 3; d++) t[d] = sigma * n[d] + tau_per_slip * sv[d];
  return stored;
}

/* Coulomb friction at a failed point: the tangential traction tau (state,
 * kept in the current plane) grows with the slip of the last step and is
 * capped at tan(phi) sigma_c. Adds it to t; returns its stored energy per
 * area tau^2 / (2 k_t). */
static double point_friction(const fdem_sim *s, const crack_params *cp, const fdem_crack_element *ce, const double g[4],
                             const double n[3], const double delta[3], double tau[3], double t[3])
{
  double on = delta[0] * n[0] + delta[1] * n[1] + delta[2] * n[2];
  double sigma_c = on < 0 ? -cp->k * on : 0, cap = cp->tan_phi * sigma_c;
  if (cap <= 0 || cp->k_t <= 0) {
    tau[0] = tau[1] = tau[2] = 0;
    return 0;
  }
  /* Slip of the last step: dt times the relative velocity v_{n-1/2} at the point. */
  double dv[3] = {0, 0, 0};
  for (int k = 0; k < 3; k++) {
    int64_t a = ce->node[0][k], b = ce->node[1][k];
    dv[0] += g[k] * (s->vx[b] - s->vx[a]);
    dv[1] += g[k] * (s->vy[b] - s->vy[a]);
    dv[2] += g[k] * (s->vz[b] - s->vz[a]);
  }
  double dn = dv[0] * n[0] + dv[1] * n[1] + dv[2] * n[2], tn = tau[0] * n[0] + tau[1] * n[1] + tau[2] * n[2];
  double mag2 = 0;
  for (int d = 0; d < 3; d++) {
    /* The traction on side 0 pulls it along the slip of side 1 (like the bond). */
    tau[d] = (tau[d] - tn * n[d]) + cp->k_t * s->dt_prev * (dv[d] - dn * n[d]); /* the slip of the interval just stepped */
    mag2 += tau[d] * tau[d];
  }
  if (mag2 > cap * cap) {
    double scale = cap / sqrt(mag2);
    for (int d = 0; d < 3; d++) tau[d] *= scale;
    mag2 = cap * cap;
  }
  for (int d = 0; d < 3; d++) t[d] += tau[d];
  return 0.5 * mag2 / cp->k_t;
}

static void element_forces(fdem_sim *s, int64_t c, double *restrict out)
{
  const fdem_crack_element *ce = &s->model->cracks[c];
  const crack_params *cp = &s->crack_par[c];
  double d[3][3], pa[3][3], pb[3][3];
  for (int k = 0; k < 3; k++) {
    int64_t a = ce->node[0][k], b = ce->node[1][k];
    pa[k][0] = s->x[a], pa[k][1] = s->y[a], pa[k][2] = s->z[a];
    pb[k][0] = s->x[b], pb[k][1] = s->y[b], pb[k][2] = s->z[b];
    for (int dim = 0; dim < 3; dim++) d[k][dim] = pb[k][dim] - pa[k][dim];
  }
  /* Mid-plane normal (both sides list their vertices in the same order). */
  double n[3], u[3], v[3];
  for (int dim = 0; dim < 3; dim++) {
    u[dim] = 0.5 * (pa[1][dim] + pb[1][dim] - pa[0][dim] - pb[0][dim]);
    v[dim] = 0.5 * (pa[2][dim] + pb[2][dim] - pa[0][dim] - pb[0][dim]);
  }
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  double inv_ln = 1.0 / sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int dim = 0; dim < 3; dim++) n[dim] *= inv_ln;

  /* Adaptive insertion's offset, in the element's frame (crack_insertion.c). */
  double off[3] = {0, 0, 0};
  if (s->ins.offset) {
    const double *o = &s->ins.offset[3 * c];
    double iu = 1.0 / sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    double e1[3] = {u[0] * iu, u[1] * iu, u[2] * iu};
    double e2[3] = {n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]};
    for (int dim = 0; dim < 3; dim++) off[dim] = o[0] * n[dim] + o[1] * e1[dim] + o[2] * e2[dim];
  }

  double A = s->crack_area0[c], f[3][3] = {{0}}, energy = 0;
  double *D = &s->crack_damage[7 * c];
  uint8_t *mode = &s->crack_point_mode[7 * c];
  int broken = s->crack_state[c] != CRACK_INTACT, failed = 0;
  for (int q = 0; q < 7; q++) {
    const double *g = crack_gauss7[q];
    double delta[3], t[3];
    for (int dim = 0; dim < 3; dim++) delta[dim] = g[0] * d[0][dim] + g[1] * d[1][dim] + g[2] * d[2][dim] + off[dim];
    double w = g[3] * A;
    int gone = broken || D[q] >= 1;
    energy += w * crack_point(cp, s->softening_integral, n, delta, gone, &D[q], &mode[q], t);
    if (gone) energy += w * point_friction(s, cp, ce, g, n, delta, &s->crack_friction[21 * c + 3 * q], t);
    failed += D[q] >= 1;
    for (int k = 0; k < 3; k++)
      for (int dim = 0; dim < 3; dim++) f[k][dim] += w * g[k] * t[dim];
  }
  if (!broken && failed >= FAIL_POINTS) s->crack_state[c] = CRACK_BREAKING;
  for (int k = 0; k < 3; k++)
    for (int dim = 0; dim < 3; dim++) {
      out[3 * k + dim] = f[k][dim];      /* side 0 is pulled toward side 1 */
      out[9 + 3 * k + dim] = -f[k][dim];
    }
  /* Work since the last step: trapezoid of the nodal forces over
   * x_n - x_{n-1} = dt v_{n-1/2}. An element that has never been damaged is
   * elastic: its work equals what it stores, so the bookkeeping starts at its
   * first damage (from the energy it stored the step before). */
  double *prev = &s->crack_prev_force[18 * c];
  int damaged = broken;
  for (int q = 0; q < 7 && !damaged; q++) damaged = D[q] > 0;
  if (!damaged) {
    s->crack_work[c] = energy;
  } else {
    /* On the first damaged step there is no previous force: the step's
     * work takes the current force alone (its error is second order). */
    int first = !s->crack_tracking[c];
    s->crack_tracking[c] = 1;
    double work = 0;
    for (int side = 0; side < 2; side++)
      for (int k = 0; k < 3; k++) {
        int64_t nd = ce->node[side][k];
        double dx[3] = {s->vx[nd], s->vy[nd], s->vz[nd]};
        for (int dim = 0; dim < 3; dim++) {
          int i = 9 * side + 3 * k + dim;
          /* out is the force on the node; the work on the element is that
           * of the opposite force. */
          work -= 0.5 * ((first ? out[i] : prev[i]) + out[i]) * dx[dim];
          prev[i] = out[i];
        }
      }
    s->crack_work[c] += s->dt_prev * work; /* from the energy stored the step before: x_n - x_{n-1} = dt_prev v */
  }
  s->crack_energy[c] = energy;
}

/* Blocks of elements: the never-damaged ones through the vectorized
 * pre-peak path (crack_intact.c), the rest, and any that reach a peak this
 * step, through element_forces. */
void crack_forces(fdem_sim *s)
{
  /* Every element, adaptive insertion's live ones (dormant ones keep zero
   * forces and energy), and over MPI ranks only the rank's local ones of
   * those. Each lane is a pure function of its element, so which elements
   * share a block does not change the bits. */
  const int adaptive = s->ins.adaptive;
  int64_t nc = adaptive ? s->ins.n_active : s->rank ? s->rank->n_cracks : s->n_cracks;
  const int64_t *list = adaptive && s->rank ? rank_active_local(s, &nc) : adaptive ? s->ins.active : s->rank ? s->rank->cracks : NULL;
  const int64_t nb = (nc + CRACK_LANES - 1) / CRACK_LANES;
  double *slots = s->corner_force + 3 * 4 * s->n_tets;
#pragma omp parallel for schedule(static)
  for (int64_t b = 0; b < nb; b++) {
    int64_t i0 = b * CRACK_LANES, idx[CRACK_LANES];
    int nl = (int)(nc - i0 < CRACK_LANES ? nc - i0 : CRACK_LANES), scalar = 0;
    for (int l = 0; l < nl; l++) idx[l] = list ? list[i0 + l] : i0 + l;
    double out[18 * CRACK_LANES], e[CRACK_LANES];
    for (int l = 0; l < nl; l++) scalar |= (s->crack_tracking[idx[l]] != 0) << l;
    if (scalar != (1 << nl) - 1) {
      scalar |= crack_block_intact(s, idx, nl, out, e);
      for (int l = 0; l < nl; l++)
        if (!(scalar >> l & 1)) s->crack_energy[idx[l]] = s->crack_work[idx[l]] = e[l]; /* elastic: work = stored */
    }
    for (int l = 0; l < nl; l++)
      if (scalar >> l & 1) element_forces(s, idx[l], &out[18 * l]);
    for (int l = 0; l < nl; l++) memcpy(&slots[9 * idx[l]], &out[18 * l], 9 * sizeof(double)); /* side 0 */
  }
}

/* The broken face on the crack's mid-surface: each corner the mean of its
 * two copies (they have moved apart by the time the element breaks). */
static void event_face(const fdem_sim *s, const fdem_crack_element *ce, double face[9])
{
  for (int k = 0; k < 3; k++) {
    int64_t a = ce->node[0][k], b = ce->node[1][k];
    face[3 * k] = 0.5 * (s->x[a] + s->x[b]);
    face[3 * k + 1] = 0.5 * (s->y[a] + s->y[b]);
    face[3 * k + 2] = 0.5 * (s->z[a] + s->z[b]);
  }
}

void crack_collect_events(fdem_sim *s)
{
  const fdem_model *m = s->model;
  /* Only an element that was evaluated can have broken: adaptive
   * insertion's live ones or a rank's local ones (in index order, as all
   * of them otherwise). Over ranks only the rank of its block records it;
   * rank_share_events gives every rank the step's events and counts them. */
  const int64_t *list = s->ins.adaptive ? s->ins.active : s->rank ? s->rank->cracks : NULL;
  const int64_t n = s->ins.adaptive ? s->ins.n_active : s->rank ? s->rank->n_cracks : s->n_cracks;
  for (int64_t i = 0; i < n; i++) {
    int64_t c = list ? list[i] : i;
    if (s->crack_state[c] != CRACK_BREAKING) continue;
    s->crack_state[c] = CRACK_BROKEN;
    if (!rank_owns_crack(s, c)) continue;
    /* The element's mode: the failure mode of most of its failed points. */
    int count[3] = {0, 0, 0};
    for (int q = 0; q < 7; q++) {
      if (s->crack_damage[7 * c + q] < 1) continue;
      uint8_t b = s->crack_point_mode[7 * c + q];
      count[b == 1 ? FDEM_MODE_I : b == 2 ? FDEM_MODE_II : FDEM_MODE_MIXED]++;
    }
    fdem_fracture_mode mode = FDEM_MODE_MIXED;
    if (count[FDEM_MODE_I] > count[FDEM_MODE_II] + count[FDEM_MODE_MIXED]) mode = FDEM_MODE_I;
    else if (count[FDEM_MODE_II] > count[FDEM_MODE_I] + count[FDEM_MODE_MIXED]) mode = FDEM_MODE_II;
    fdem_fracture_event *e = &s->events[s->n_events++];
    e->time = s->time;
    e->step = s->step;
    e->element = c;
    e->area = s->crack_area0[c];
    e->mode = mode;
    e->energy = s->crack_work[c] - s->crack_energy[c];
    for (int d = 0; d < 3; d++) e->centroid[d] = 0;
    for (int side = 0; side < 2; side++)
      for (int k = 0; k < 3; k++) {
        int64_t nd = m->cracks[c].node[side][k];
        e->centroid[0] += s->x[nd] / 6, e->centroid[1] += s->y[nd] / 6, e->centroid[2] += s->z[nd] / 6;
      }
    event_face(s, &m->cracks[c], e->face);
    if (!s->rank) s->n_broken[mode]++;
  }
}

double crack_dissipated(const fdem_sim *s)
{
  double stored, dissipated;
  det_sum2(s->crack_energy, s->crack_work, s->n_cracks, 1, s->block_sums, &stored, &dissipated);
  return dissipated;
}
