/* Crack elements: the bond across every internal face of the breakable
 * region, evaluated at the 7 points of Dunavant's degree-5 rule on the
 * triangle (seed paper, Figure 1).
 *
 * This first version carries the pre-peak branch only, linearized: a bond
 * traction t = (p_f / h) delta, delta the separation of the two faces at the
 * point, with h the element size (mean edge of the triangle). It holds the
 * breakable region together with the artificial compliance of intrinsic
 * cohesive elements (E_eff/E = 1/(1 + E/p_f) in 1D); softening, Mode I/II
 * and breaking come with the fracture issue and slot into crack_point().
 *
 * Like tets, a crack element writes its 6 nodal forces to its own slots.
 */
#include <math.h>
#include <stdlib.h>

#include "sim_internal.h"

/* Dunavant (1985) degree 5: barycentric coordinates and weights (sum 1). */
static const double gauss7[7][4] = {
    {1.0 / 3, 1.0 / 3, 1.0 / 3, 0.225},
    {0.059715871789770, 0.470142064105115, 0.470142064105115, 0.132394152788506},
    {0.470142064105115, 0.059715871789770, 0.470142064105115, 0.132394152788506},
    {0.470142064105115, 0.470142064105115, 0.059715871789770, 0.132394152788506},
    {0.797426985353087, 0.101286507323456, 0.101286507323456, 0.125939180544827},
    {0.101286507323456, 0.797426985353087, 0.101286507323456, 0.125939180544827},
    {0.101286507323456, 0.101286507323456, 0.797426985353087, 0.125939180544827},
};

fdem_status crack_init(fdem_sim *s, fdem_error *err)
{
  const fdem_model *m = s->model;
  s->n_cracks = m->n_cracks;
  if (s->n_cracks == 0) return FDEM_OK;
  s->crack_area0 = malloc((size_t)s->n_cracks * sizeof(double));
  s->crack_stiffness = malloc((size_t)s->n_cracks * sizeof(double));
  s->crack_energy = calloc((size_t)s->n_cracks, sizeof(double));
  if (!s->crack_area0 || !s->crack_stiffness || !s->crack_energy)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld crack elements", (long long)s->n_cracks);
  for (int64_t c = 0; c < s->n_cracks; c++) {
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
    const fdem_material *mat = &s->scene->material; /* crack properties: the default material */
    int v0 = m->tet_volume[m->cracks[c].tet[0]];
    if (v0 >= 0 && v0 < m->n_volumes) mat = fdem_scene_material_for(s->scene, m->volume_names[v0]);
    s->crack_stiffness[c] = mat->fracture_penalty / edge;
  }
  return FDEM_OK;
}

void crack_forces(fdem_sim *s)
{
  const fdem_model *m = s->model;
  const int64_t nc = s->n_cracks;
  double *slots = s->corner_force + 3 * 4 * s->n_tets;
#pragma omp parallel for schedule(static)
  for (int64_t c = 0; c < nc; c++) {
    const fdem_crack_element *ce = &m->cracks[c];
    double d[3][3]; /* separation at each vertex: side 1 - side 0 */
    for (int k = 0; k < 3; k++) {
      int64_t a = ce->node[0][k], b = ce->node[1][k];
      d[k][0] = s->x[b] - s->x[a], d[k][1] = s->y[b] - s->y[a], d[k][2] = s->z[b] - s->z[a];
    }
    double kA = s->crack_stiffness[c] * s->crack_area0[c], f[3][3] = {{0}}, energy = 0;
    for (int q = 0; q < 7; q++) {
      const double *g = gauss7[q];
      double delta[3];
      for (int dim = 0; dim < 3; dim++) delta[dim] = g[0] * d[0][dim] + g[1] * d[1][dim] + g[2] * d[2][dim];
      double w = g[3] * kA;
      energy += 0.5 * w * (delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]);
      for (int k = 0; k < 3; k++)
        for (int dim = 0; dim < 3; dim++) f[k][dim] += w * g[k] * delta[dim];
    }
    double *out = &slots[18 * c];
    for (int k = 0; k < 3; k++)
      for (int dim = 0; dim < 3; dim++) {
        out[3 * k + dim] = f[k][dim];        /* side 0 is pulled toward side 1 */
        out[9 + 3 * k + dim] = -f[k][dim];
      }
    s->crack_energy[c] = energy;
  }
}

/* Per node, the crack stiffness it feels is bounded by the sum over its
 * crack elements of 2 k A / 3 (Gershgorin over the pair: the consistent
 * point integral has row sum A/3); with the node's mass that is a frequency
 * bound, and dt = 2 / omega. */
double crack_stable_step(const fdem_sim *s)
{
  if (s->n_cracks == 0) return INFINITY;
  double *stiff = s->node_scratch; /* n_nodes entries, free outside the step */
  for (int64_t n = 0; n < s->n_nodes; n++) stiff[n] = 0;
  for (int64_t c = 0; c < s->n_cracks; c++)
    for (int side = 0; side < 2; side++)
      for (int k = 0; k < 3; k++)
        stiff[s->model->cracks[c].node[side][k]] += 2 * s->crack_stiffness[c] * s->crack_area0[c] / 3;
  double best = INFINITY;
  for (int64_t n = 0; n < s->n_nodes; n++)
    if (stiff[n] > 0) best = fmin(best, 2 * sqrt(s->mass[n] / stiff[n]));
  return best;
}
