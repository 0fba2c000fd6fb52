/* Adaptive insertion of crack elements (breakable.insertion "adaptive").
 *
 * The model is split and every crack element preallocated as for initial
 * insertion, so that nothing is allocated in the step. A breakable face
 * starts dormant: its element is not evaluated, and its two sides' node
 * copies are tied. Copies tied directly or through other dormant faces form
 * a group that moves as one node (sim.c sums the group's forces and masses
 * at its lowest member, the leader, and gives every member the velocity):
 * the rock there is the plain continuum of shared nodes, without the crack
 * penalty's compliance.
 *
 * Every step, after the tets' forces, each dormant face's traction is
 * estimated from the two tets beside it: for a linear tet the corner force
 * at the corner opposite a face is A/3 times the nominal traction on that
 * face, t = P N, so the face's traction is 3 (h_a - h_b) / (2 A), the mean
 * of both sides' estimates; every RECOVERY_EVERY steps also at its vertices,
 * from the stress recovered there (stress_recovery.c: the mean lags a steep
 * gradient such as a cavity wall's). When either reaches the threshold
 * fraction of the strength envelope (tension f_t, or shear c + sigma_c tan
 * phi), or a live element starts to soften (it is the crack front), the face
 * and every other dormant face at its three vertices are released: their
 * ties go, and a group that they cut apart splits into the connected sets
 * of copies that the remaining dormant faces still tie. The vertices of a
 * face near failure are then free to part as with initial insertion (a
 * crack through an unstructured mesh runs along faces of every orientation
 * around a vertex, not only those that carry the highest traction).
 *
 * A released element is inserted (evaluated from then on) at the step a
 * split first parts its copies, with the separation offset at which its own
 * law carries the face's traction at that moment (the pre-peak branch
 * inverted): the force on the faces does not jump, and the energy it then
 * stores is booked as put in. Until then its force would cancel inside the
 * groups, so it is not evaluated at all.
 *
 * Everything here is a function of the state in a fixed order (the checks
 * in parallel, one flag per element; the insertions serial in element
 * order), so the run is the same bits on any thread count, and the groups
 * are rebuilt from the dormant flags on resume (the same partition, the
 * same member order).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

enum { RECOVERY_EVERY = 4 };

static int tied_vertex(const fdem_crack_element *ce, int k) { return ce->node[0][k] != ce->node[1][k]; }
static int latent(const fdem_sim *s, int64_t c);
static fdem_status prestress_elements(fdem_sim *s, fdem_error *err);

fdem_status insertion_init(fdem_sim *s, fdem_error *err)
{
  insertion_state *in = &s->ins;
  const fdem_model *m = s->model;
  const int64_t nc = s->n_cracks, nn = s->n_nodes;
  if (nc == 0) return FDEM_OK;
  if (!s->scene->breakable.adaptive) return s->tc.has_prestress ? prestress_elements(s, err) : FDEM_OK;
  in->adaptive = 1;
  in->threshold = s->scene->breakable.insertion_threshold;
  in->dormant = calloc((size_t)nc, 1);
  in->freed = calloc((size_t)nc, 1);
  in->want = calloc((size_t)nc, 1);
  in->cut = malloc((size_t)nc * 3 * sizeof(int64_t));
  in->split_stamp = calloc((size_t)nn + 1, sizeof(int64_t));
  in->has_live = calloc((size_t)nn + 1, 1);
  in->quiet_bound = malloc((size_t)nc * sizeof(double));
  in->face_slot = malloc((size_t)nc * 2 * sizeof(int32_t));
  in->active_flag = calloc((size_t)nc, 1);
  in->checking = calloc((size_t)nc, 1);
  in->check = malloc((size_t)nc * sizeof(int64_t));
  in->offset = calloc((size_t)nc * 3, sizeof(double));
  in->active = malloc((size_t)nc * sizeof(int64_t));
  in->new_list = malloc((size_t)nc * sizeof(int64_t));
  in->new_late = calloc((size_t)nc, 1);
  in->tie_start = calloc((size_t)nn + 1, sizeof(int64_t));
  int32_t **node_arrays[] = {&in->leader, &in->perm, &in->gstart, &in->gcount, &in->label, &in->stack, &in->members, &in->comp_last};
  int oom = !in->dormant || !in->freed || !in->want || !in->cut || !in->split_stamp || !in->offset || !in->active ||
            !in->new_list || !in->new_late || !in->tie_start || !in->has_live || !in->quiet_bound || !in->face_slot ||
            !in->active_flag || !in->checking || !in->check;
  for (size_t i = 0; i < sizeof node_arrays / sizeof *node_arrays; i++)
    oom |= !(*node_arrays[i] = malloc((size_t)(nn > 0 ? nn : 1) * sizeof(int32_t)));
  if (oom) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for adaptive insertion");
  /* The breakable region's faces start dormant; planes (initial cracks,
   * joints) are crack elements from the start. */
  for (int64_t c = 0; c < nc; c++) in->dormant[c] = m->cracks[c].initial < 0, in->freed[c] = !in->dormant[c];
  /* The traction t = 1.5 (h_a - h_b) / A of a face (face_traction) cannot
   * reach the threshold while |t| <= threshold min(f_t, c): then sigma and
   * tau are both below it (f_s >= c). The common case costs one compare. */
  for (int64_t c = 0; c < nc; c++) {
    const crack_params *cp = &s->crack_par[c];
    double b = in->threshold * fmin(cp->f_t, cp->c) * s->crack_area0[c] / 1.5;
    in->quiet_bound[c] = b * b;
    for (int k = 0; k < 2; k++) in->face_slot[2 * c + k] = (int32_t)(4 * m->cracks[c].tet[k] + m->cracks[c].local[k]);
  }
  for (int64_t c = 0; c < nc; c++)
    for (int k = 0; in->dormant[c] && k < 3; k++)
      if (tied_vertex(&m->cracks[c], k)) in->tie_start[m->cracks[c].node[0][k] + 1]++, in->tie_start[m->cracks[c].node[1][k] + 1]++;
  for (int64_t n = 0; n < nn; n++) in->tie_start[n + 1] += in->tie_start[n];
  in->tie = malloc((size_t)(in->tie_start[nn] > 0 ? in->tie_start[nn] : 1) * sizeof(int64_t));
  int64_t n_mesh = 0; /* mesh nodes: an unused one can make this exceed the model's */
  for (int64_t n = 0; n < nn; n++) n_mesh = m->node_origin[n] + 1 > n_mesh ? m->node_origin[n] + 1 : n_mesh;
  int64_t *fill = malloc((size_t)(nn > n_mesh ? nn : n_mesh > 0 ? n_mesh : 1) * sizeof(int64_t));
  if (!in->tie || !fill) {
    free(fill);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for adaptive insertion");
  }
  memcpy(fill, in->tie_start, (size_t)nn * sizeof(int64_t));
  for (int64_t c = 0; c < nc; c++)
    for (int k = 0; in->dormant[c] && k < 3; k++)
      if (tied_vertex(&m->cracks[c], k)) in->tie[fill[m->cracks[c].node[0][k]]++] = c, in->tie[fill[m->cracks[c].node[1][k]]++] = c;
  /* The same elements by mesh node (all copies of a vertex together). */
  in->vertex_start = calloc((size_t)n_mesh + 1, sizeof(int64_t));
  in->vertex_elems = malloc((size_t)(3 * nc + 1) * sizeof(int64_t));
  in->vertex_dormant = malloc((size_t)(n_mesh + 1) * sizeof(int32_t));
  in->n_mesh_nodes = n_mesh;
  if (!in->vertex_start || !in->vertex_elems || !in->vertex_dormant) {
    free(fill);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for adaptive insertion");
  }
  for (int64_t c = 0; c < nc; c++)
    for (int k = 0; in->dormant[c] && k < 3; k++) in->vertex_start[m->node_origin[m->cracks[c].node[0][k]] + 1]++;
  for (int64_t v = 0; v < n_mesh; v++) in->vertex_start[v + 1] += in->vertex_start[v];
  memcpy(fill, in->vertex_start, (size_t)n_mesh * sizeof(int64_t));
  for (int64_t c = 0; c < nc; c++)
    for (int k = 0; in->dormant[c] && k < 3; k++) in->vertex_elems[fill[m->node_origin[m->cracks[c].node[0][k]]]++] = c;
  free(fill);
  insertion_rebuild(s);
  return recovery_init(s, err);
}

void insertion_free(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  void *p[] = {in->dormant, in->freed,  in->want,       in->cut,       in->split_stamp, in->vertex_start,
               in->vertex_elems, in->vertex_dormant, in->offset, in->active, in->new_list, in->new_late, in->tie_start, in->tie,
               in->leader, in->perm, in->gstart, in->gcount, in->has_live, in->quiet_bound,
               in->face_slot, in->active_flag, in->checking, in->check, in->label, in->stack, in->members, in->comp_last};
  for (size_t i = 0; i < sizeof p / sizeof *p; i++) free(p[i]);
  groups_free(s);
  recovery_free(s);
}

static int32_t find_root(int32_t *parent, int32_t a)
{
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

void insertion_rebuild(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  const fdem_model *m = s->model;
  if (!in->adaptive) return;
  in->n_active = 0;
  /* Union-find with the lower root kept: each set's root is its lowest node. */
  int32_t *parent = in->label;
  for (int64_t n = 0; n < s->n_nodes; n++) parent[n] = (int32_t)n;
  for (int64_t c = 0; c < s->n_cracks; c++)
    for (int k = 0; in->dormant[c] && k < 3; k++) {
      if (!tied_vertex(&m->cracks[c], k)) continue;
      int32_t a = find_root(parent, (int32_t)m->cracks[c].node[0][k]), b = find_root(parent, (int32_t)m->cracks[c].node[1][k]);
      if (a < b) parent[b] = a;
      else if (b < a) parent[a] = b;
    }
  /* Leaders, group sizes, then each group's range of perm in order of its
   * leader and its members in increasing order. */
  for (int64_t n = 0; n < s->n_nodes; n++) in->gcount[n] = 0;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    in->leader[n] = find_root(parent, (int32_t)n);
    in->gcount[in->leader[n]]++;
  }
  int32_t at = 0;
  for (int64_t n = 0; n < s->n_nodes; n++)
    if (in->leader[n] == n) in->gstart[n] = at, at += in->gcount[n], in->comp_last[n] = in->gstart[n];
  for (int64_t n = 0; n < s->n_nodes; n++) in->perm[in->comp_last[in->leader[n]]++] = (int32_t)n;
  for (int64_t i = 0; i < 4 * s->n_tets; i++) s->tet_node[i] = in->leader[m->tet[i]];
  /* The active elements: the planes', and the released ones that groups no
   * longer hold together (a released element is activated the step a split
   * first parts it, and groups only ever split). */
  for (int64_t n = 0; n < s->n_nodes; n++) in->has_live[n] = 0;
  for (int64_t v = 0; v < in->n_mesh_nodes; v++) in->vertex_dormant[v] = 0;
  for (int64_t c = 0; c < s->n_cracks; c++)
    for (int k = 0; in->dormant[c] && k < 3; k++) in->vertex_dormant[m->node_origin[m->cracks[c].node[0][k]]]++;
  for (int64_t c = 0; c < s->n_cracks; c++) {
    in->active_flag[c] = m->cracks[c].initial >= 0 || (!in->dormant[c] && !latent(s, c));
    if (!in->active_flag[c]) continue;
    in->active[in->n_active++] = c;
    for (int k = 0; k < 6; k++) in->has_live[m->cracks[c].node[k / 3][k % 3]] = 1;
  }
  in->active_version++;
  groups_layout(s, 0, (int32_t)s->n_nodes, 0);
}

/* Splits the group led by L into the sets of its members that dormant
 * elements still tie together (breadth-first through the ties), each led
 * by its lowest member, members in increasing order as before. */
static void split_group(fdem_sim *s, int32_t L)
{
  insertion_state *in = &s->ins;
  const fdem_model *m = s->model;
  const int32_t count = in->gcount[L], first_at = in->gstart[L];
  int32_t *range = &in->perm[first_at];
  if (count == 1) return;
  for (int32_t i = 0; i < count; i++) in->label[range[i]] = -1;
  int32_t comps = 0;
  for (int32_t i = 0; i < count; i++) {
    int32_t root = range[i];
    if (in->label[root] >= 0) continue;
    int64_t top = 0;
    in->stack[top++] = root;
    in->label[root] = comps;
    while (top > 0) {
      int32_t u = in->stack[--top];
      for (int64_t j = in->tie_start[u]; j < in->tie_start[u + 1]; j++) {
        int64_t c = in->tie[j];
        if (!in->dormant[c]) continue;
        const fdem_crack_element *ce = &m->cracks[c];
        for (int k = 0; k < 3; k++) {
          int64_t a = ce->node[0][k], b = ce->node[1][k];
          int64_t v = a == u ? b : b == u ? a : -1;
          if (v >= 0 && v != u && in->label[v] < 0) in->label[v] = comps, in->stack[top++] = (int32_t)v;
        }
      }
    }
    comps++;
  }
  if (comps == 1) return;
  /* The members that nothing but their tets read have not been written
   * since the group formed (group_gather.c): they take the leader's state. */
  for (int32_t i = 0; i < count; i++) take_leader_state(s, range[i], L);
  /* A stable counting sort of the range by part: each part keeps its
   * members in increasing order, and the parts come in order of their
   * leaders (the roots were taken in increasing order). */
  int32_t *size = in->comp_last, *fill = in->stack; /* the stack is free again */
  for (int32_t j = 0; j < comps; j++) size[j] = 0;
  for (int32_t i = 0; i < count; i++) size[in->label[range[i]]]++;
  for (int32_t j = 0, at = 0; j < comps; j++) fill[j] = at, at += size[j];
  for (int32_t i = 0; i < count; i++) in->members[fill[in->label[range[i]]]++] = range[i];
  memcpy(range, in->members, (size_t)count * sizeof *range);
  /* The released, not yet active elements at these copies: a split may have parted them. */
  for (int32_t i = 0; i < count; i++)
    for (int64_t j = in->tie_start[range[i]]; j < in->tie_start[range[i] + 1]; j++) {
      int64_t c = in->tie[j];
      if (in->dormant[c] || in->active_flag[c] || in->checking[c]) continue;
      in->checking[c] = 1;
      in->check[in->n_check++] = c;
    }
  int32_t lead = -1;
  for (int32_t i = 0; i < count; i++) {
    int32_t n = range[i];
    if (i == 0 || in->label[n] != in->label[range[i - 1]]) { /* the first member of a part leads it */
      lead = n;
      in->gstart[n] = first_at + i;
      in->gcount[n] = size[in->label[n]];
    }
    in->leader[n] = lead;
  }
  /* Each member's tets now read its part's leader. */
  const int32_t *start = s->corner_start, *list = s->corner_list;
  const int64_t tet_slots = 4 * s->n_tets;
  for (int32_t i = 0; i < count; i++) {
    int32_t n = range[i];
    for (int32_t e = start[n]; e < start[n + 1] && (list[e] >> 1) < tet_slots; e++) s->tet_node[list[e] >> 1] = in->leader[n];
  }
  groups_layout(s, first_at, count, in->goff[L]);
}

/* The current unit normal of element c (side 0 to side 1) and its
 * in-plane edge direction. */
static void face_frame(const fdem_sim *s, int64_t c, double n[3], double e1[3])
{
  const int64_t *copy = s->model->cracks[c].node[0];
  const int64_t nd[3] = {s->ins.leader[copy[0]], s->ins.leader[copy[1]], s->ins.leader[copy[2]]}; /* where they are */
  double u[3] = {s->x[nd[1]] - s->x[nd[0]], s->y[nd[1]] - s->y[nd[0]], s->z[nd[1]] - s->z[nd[0]]};
  double v[3] = {s->x[nd[2]] - s->x[nd[0]], s->y[nd[2]] - s->y[nd[0]], s->z[nd[2]] - s->z[nd[0]]};
  n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
  double inv_n = 1 / sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), inv_u = 1 / sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (int d = 0; d < 3; d++) n[d] *= inv_n, e1[d] = u[d] * inv_u;
}

/* The face's traction on side 0 (nominal, per reference area) from the two
 * tets' corner forces, and its current frame. */
static void face_traction(const fdem_sim *s, int64_t c, double t[3], double n[3], double e1[3])
{
  const fdem_crack_element *ce = &s->model->cracks[c];
  const double *ha = &s->corner_force[12 * ce->tet[0] + 3 * ce->local[0]];
  const double *hb = &s->corner_force[12 * ce->tet[1] + 3 * ce->local[1]];
  double scale = 1.5 / s->crack_area0[c];
  for (int d = 0; d < 3; d++) t[d] = scale * (ha[d] - hb[d]);
  face_frame(s, c, n, e1);
}

/* Normal stress (tension positive) and shear traction vector of t on n. */
static double split_traction(const double t[3], const double n[3], double tau[3])
{
  double sigma = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
  for (int d = 0; d < 3; d++) tau[d] = t[d] - sigma * n[d];
  return sigma;
}

/* Traction t on normal n past the threshold fraction of the envelope. */
static int past_threshold(const fdem_sim *s, int64_t c, const double t[3], const double n[3])
{
  double tau[3], sigma = split_traction(t, n, tau), thr = s->ins.threshold;
  const crack_params *cp = &s->crack_par[c];
  double f_s = cp->c + (sigma < 0 ? -sigma * cp->tan_phi : 0);
  double tau2 = tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2];
  return sigma > thr * cp->f_t || tau2 > thr * thr * f_s * f_s;
}

/* The face's mean traction (its two tets'), or the recovered stress at one
 * of its vertices on its reference normal (stress_recovery.c), past the
 * threshold: the tests of `mask` (bit 0 the mean, bit k + 1 vertex k; over
 * MPI ranks each rank makes those whose data it computes, rank_insertion.c).
 * Each test is skipped where a one-compare bound rules it out. */
static int reaches_threshold(const fdem_sim *s, int64_t c, int with_vertices, unsigned mask)
{
  const insertion_state *in = &s->ins;
  const double *ha = &s->corner_force[3 * (int64_t)in->face_slot[2 * c]];
  const double *hb = &s->corner_force[3 * (int64_t)in->face_slot[2 * c + 1]];
  double d0 = ha[0] - hb[0], d1 = ha[1] - hb[1], d2 = ha[2] - hb[2];
  const int32_t *fv = &in->face_vertex[3 * c];
  int mean_quiet = !(mask & 1) || d0 * d0 + d1 * d1 + d2 * d2 <= in->quiet_bound[c];
  double vq = in->vertex_quiet[c];
  unsigned loud = 0; /* the vertices whose |P|_F could reach the threshold */
  for (int k = 0; with_vertices && k < 3; k++) loud |= (unsigned)(mask >> (k + 1) & 1 && in->rec_vertex_norm2[fv[k]] > vq) << k;
  if (mean_quiet && !loud) return 0;
  double t[3], n[3], e1[3];
  face_traction(s, c, t, n, e1);
  if (!mean_quiet && past_threshold(s, c, t, n)) return 1;
  const double *N = &in->face_normal0[3 * c];
  for (int k = 0; k < 3; k++) {
    if (!(loud >> k & 1)) continue;
    const double *P = &in->rec_vertex_stress[9 * (int64_t)fv[k]];
    for (int a = 0; a < 3; a++) t[a] = P[3 * a] * N[0] + P[3 * a + 1] * N[1] + P[3 * a + 2] * N[2];
    if (past_threshold(s, c, t, n)) return 1;
  }
  return 0;
}

/* The separation offset at which element c's own law carries the nominal
 * traction t on the pre-peak branch of crack.c's law (sigma = (2x - x^2)
 * f_t, x = o / o_p in tension, k o in compression; tau = (2y - y^2) f_s,
 * y = s / s_p), in the element's frame (n, e1, e2 = n x e1) so that it turns
 * with the element. A traction already past the envelope is capped at it:
 * returns 1 then (late). */
static int offset_for_traction(const crack_params *cp, const double t[3], const double n[3], const double e1[3],
                               double off[3])
{
  double tau[3], sigma = split_traction(t, n, tau);
  int late = 0;
  if (sigma > cp->f_t) sigma = cp->f_t, late = 1;
  double o0 = sigma > 0 ? (1 - sqrt(1 - sigma / cp->f_t)) * cp->o_p : sigma / cp->k;
  double sigma_c = o0 < 0 ? -cp->k * o0 : 0, f_s = cp->c + sigma_c * cp->tan_phi, s_p = f_s * cp->two_over_k;
  double tmag = sqrt(tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]), s0 = 0;
  if (tmag > f_s) tmag = f_s, late = 1;
  if (f_s > 0 && tmag > 0) s0 = (1 - sqrt(1 - tmag / f_s)) * s_p;
  double e2[3] = {n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]};
  double a1 = 0, a2 = 0, inv_t = tmag > 0 ? 1 / sqrt(tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]) : 0;
  for (int d = 0; d < 3; d++) a1 += tau[d] * e1[d] * inv_t, a2 += tau[d] * e2[d] * inv_t;
  off[0] = o0, off[1] = s0 * a1, off[2] = s0 * a2;
  return late;
}

/* Makes element c live, carrying the face's traction at this moment (over
 * MPI ranks the traction is the owner's of its vertex 0: rank_share_offsets). */
static void activate_element(fdem_sim *s, int64_t c)
{
  insertion_state *in = &s->ins;
  double t[3], n[3], e1[3];
  face_traction(s, c, t, n, e1);
  in->new_late[in->n_new] = (uint8_t)offset_for_traction(&s->crack_par[c], t, n, e1, &in->offset[3 * c]);
  in->active_flag[c] = 1;
  for (int k = 0; k < 6; k++) {
    int64_t nd = s->model->cracks[c].node[k / 3][k % 3];
    in->has_live[nd] = 1;
    groups_mark_slow(s, nd);
  }
  in->new_list[in->n_new++] = c;
  in->inserted++;
}

/* Initial insertion under an in-situ stress: the breakable region's
 * elements start carrying it, t = S0 N on their reference normal (F = I at
 * t = 0), so that each node copy is in balance at t = 0 as the continuum's
 * node is. Without this they started at zero traction, out of balance by
 * S0 N A / 3 at every copy: the release rang through the whole region
 * (kinetic energy 15 times the excavation's own) and damaged elements at
 * the cavity wall before any injection. Planes (initial cracks, joints)
 * keep starting unloaded. */
static fdem_status prestress_elements(fdem_sim *s, fdem_error *err)
{
  const fdem_model *m = s->model;
  const double *p = s->tc.prestress;
  const double S[3][3] = {{p[0], p[5], p[4]}, {p[5], p[1], p[3]}, {p[4], p[3], p[2]}};
  s->ins.offset = calloc((size_t)s->n_cracks * 3, sizeof(double));
  if (!s->ins.offset) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the crack elements' prestress");
  for (int64_t c = 0; c < s->n_cracks; c++) {
    if (m->cracks[c].initial >= 0) continue;
    const int64_t *nd = m->cracks[c].node[0];
    double u[3] = {m->x0[nd[1]] - m->x0[nd[0]], m->y0[nd[1]] - m->y0[nd[0]], m->z0[nd[1]] - m->z0[nd[0]]};
    double v[3] = {m->x0[nd[2]] - m->x0[nd[0]], m->y0[nd[2]] - m->y0[nd[0]], m->z0[nd[2]] - m->z0[nd[0]]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]}, e1[3], t[3];
    double inv_n = 1 / sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), inv_u = 1 / sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int d = 0; d < 3; d++) n[d] *= inv_n, e1[d] = u[d] * inv_u;
    for (int a = 0; a < 3; a++) t[a] = S[a][0] * n[0] + S[a][1] * n[1] + S[a][2] * n[2];
    offset_for_traction(&s->crack_par[c], t, n, e1, &s->ins.offset[3 * c]);
  }
  return FDEM_OK;
}

/* A released element whose copies all still move together (each vertex's
 * two copies in one group) carries nothing that matters: its force would
 * cancel inside the groups. It waits, unevaluated, for a split. */
static int latent(const fdem_sim *s, int64_t c)
{
  const fdem_crack_element *ce = &s->model->cracks[c];
  for (int k = 0; k < 3; k++)
    if (tied_vertex(ce, k) && s->ins.leader[ce->node[0][k]] != s->ins.leader[ce->node[1][k]]) return 0;
  return 1;
}

/* Whether any vertex of element c still has a dormant element. */
static int near_dormant(const insertion_state *in, const fdem_model *m, int64_t c)
{
  const int64_t *nd = m->cracks[c].node[0];
  return in->vertex_dormant[m->node_origin[nd[0]]] || in->vertex_dormant[m->node_origin[nd[1]]] ||
         in->vertex_dormant[m->node_origin[nd[2]]];
}

/* Face c no longer ties its copies; the groups at its vertices may split.
 * An element whose vertices keep no dormant element has nothing left to
 * release: it is marked freed and no longer checked (its check could only
 * free those vertices again). */
static void release_face(fdem_sim *s, int64_t c)
{
  insertion_state *in = &s->ins;
  const fdem_model *m = s->model;
  const fdem_crack_element *ce = &m->cracks[c];
  in->dormant[c] = 0;
  in->released++;
  for (int k = 0; k < 3; k++) {
    if (tied_vertex(ce, k)) in->cut[in->n_cut++] = ce->node[0][k];
    int64_t v = m->node_origin[ce->node[0][k]];
    if (--in->vertex_dormant[v] > 0) continue;
    for (int64_t j = in->vertex_start[v]; j < in->vertex_start[v + 1]; j++)
      if (!near_dormant(in, m, in->vertex_elems[j])) in->freed[in->vertex_elems[j]] = 1;
  }
}

/* Face c's traction reached the threshold: it and every dormant face at
 * its vertices are released. */
static void free_vertices(fdem_sim *s, int64_t c)
{
  insertion_state *in = &s->ins;
  const fdem_model *m = s->model;
  in->freed[c] = 1;
  if (in->dormant[c]) release_face(s, c);
  for (int k = 0; k < 3; k++) {
    int64_t v = m->node_origin[m->cracks[c].node[0][k]];
    for (int64_t j = in->vertex_start[v]; j < in->vertex_start[v + 1]; j++)
      if (in->dormant[in->vertex_elems[j]]) release_face(s, in->vertex_elems[j]);
  }
}

void insertion_step(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  in->n_new = in->n_cut = 0;
  if (!in->adaptive) return;
  const int64_t nc = s->n_cracks;
  /* The faces' second tets are scattered: their corner forces are asked
   * for CHECK_AHEAD faces on. */
  enum { CHECK_AHEAD = 32 };
  /* The vertex stresses every RECOVERY_EVERY steps (a quarter of the
   * check's cost; the load moves a face's traction by a part in 1e3 of its
   * threshold in that time on the seed case), the face means every step. */
  const int with_vertices = s->step % RECOVERY_EVERY == 0;
  if (with_vertices) recovery_update(s);
  const uint8_t *mask = s->rank ? s->rank->check_mask : NULL; /* over MPI ranks: what this rank checks */
#pragma omp parallel for schedule(static)
  for (int64_t c = 0; c < nc; c++) {
    if (c + CHECK_AHEAD < nc) __builtin_prefetch(&s->corner_force[3 * (int64_t)in->face_slot[2 * (c + CHECK_AHEAD) + 1]]);
    if (!in->freed[c] && (!mask || mask[c])) in->want[c] = (uint8_t)reaches_threshold(s, c, with_vertices, mask ? mask[c] : 0xf);
  }
  /* A live element that has started to soften is the crack front: its
   * vertices are freed too, whatever its tets' traction says. Otherwise an
   * element ahead of a tip, inserted with a tied far vertex, can only open
   * at the tip and locks: the tip's relief lowers the mean traction that
   * would free that vertex (coarse seed case: the pressure after breakdown
   * 0.39 MPa on average, against initial insertion's 0.27). */
  for (int64_t i = 0; i < in->n_active; i++) {
    int64_t c = in->active[i];
    if (!in->freed[c] && s->crack_tracking[c] && (!mask || mask[c] & 1)) in->want[c] = 1;
  }
  if (s->rank) { /* every rank's, applied alike on every rank; MPI's errors abort the run */
    fdem_error err = {0};
    (void)rank_share_wants(s, &err);
  }
  for (int64_t c = 0; c < nc; c++) {
    uint64_t word; /* eight flags at a time: almost all are 0 */
    if (c % 8 == 0 && c + 8 <= nc && (memcpy(&word, &in->want[c], 8), word == 0)) {
      c += 7;
      continue;
    }
    if (in->want[c]) free_vertices(s, c), in->want[c] = 0;
  }
  if (!in->n_cut) return;
  /* Each cut group split once, after all of the step's releases: its parts
   * are the connected sets under the final dormant flags. */
  in->n_check = 0;
  for (int64_t i = 0; i < in->n_cut; i++) {
    int64_t n = in->cut[i];
    if (in->split_stamp[n] == s->step + 1) continue;
    int32_t L = in->leader[n];
    for (int32_t k = 0; k < in->gcount[L]; k++) in->split_stamp[in->perm[in->gstart[L] + k]] = s->step + 1;
    split_group(s, L);
  }
  /* Released elements that a split has just parted get their state now,
   * from the traction the face carries at this moment, in element order. */
  sort_indices(in->check, in->n_check);
  for (int64_t i = 0; i < in->n_check; i++) {
    int64_t c = in->check[i];
    in->checking[c] = 0;
    if (!latent(s, c)) activate_element(s, c);
  }
  if (!in->n_new) return;
  if (s->rank) {
    fdem_error err = {0};
    (void)rank_share_offsets(s, &err);
  }
  for (int64_t i = 0; i < in->n_new; i++) in->late += in->new_late[i];
  in->active_version++;
  /* The new elements merged into the active list, from its end (in place). */
  for (int64_t i = in->n_active - 1, j = in->n_new - 1, k = in->n_active + in->n_new - 1; j >= 0; k--)
    in->active[k] = i >= 0 && in->active[i] > in->new_list[j] ? in->active[i--] : in->new_list[j--];
  in->n_active += in->n_new;
}

void insertion_book_energy(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  if (s->rank && in->n_new) { /* each from a rank that computed it */
    fdem_error err = {0};
    (void)rank_share_new_energy(s, &err);
  }
  for (int64_t i = 0; i < in->n_new; i++) {
    int64_t c = in->new_list[i];
    double e = s->rank ? s->node_scratch[i] : s->crack_energy[c];
    in->inserted_energy += e;
    s->energy.initial += e;
    /* An element inserted at its peak (late) can pass it on its first
     * evaluation by a rounding step: it is then tracked as damaged, its work
     * integrated from the energy stored the step before, which for it is
     * the energy it started with. */
    if (s->crack_tracking[c]) s->crack_work[c] += e;
  }
}
