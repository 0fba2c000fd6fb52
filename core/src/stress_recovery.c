/* Recovered stress at the vertices of dormant faces, for adaptive insertion's
 * check (crack_insertion.c).
 *
 * A linear tet's stress is constant, so the traction that a face's two tets
 * give is their mean over the face. Where the stress varies steeply across
 * an element (the wall of a cavity carries the Kirsch concentration, (a/r)^2
 * and (a/r)^4 terms) that mean lags the stress at the face's vertex on the
 * wall: on the seed's mesh it is near the value 0.3 h from the wall. Without
 * an in-situ stress the lag scales with the load and the threshold's margin
 * (1 - theta) covers it; with one it does not: the wall's compression
 * relaxes toward the wall, so the mean stays compressive long after the
 * wall's own hoop stress is tensile (Hubbert-Willis was 43-57% high).
 *
 * So each vertex also gets a recovered stress: a linear least-squares fit
 * of the first Piola-Kirchhoff stresses of the tets around it, at their
 * centroids weighted by volume, evaluated at the vertex (Zienkiewicz and
 * Zhu's patch recovery, here with tet values for sampling points). The fit
 * is linear in the data, so it is a fixed weight per (vertex, tet), computed
 * once in the reference configuration. A patch too small or too flat to fit
 * a plane (fewer than 4 tets, centroids nearly coplanar), or whose weights
 * would amplify noise (sum of |w| above AMPLIFICATION_MAX), grows by a
 * ring (the tets that share a vertex with it); if that fails too, the
 * vertex takes its tets' volume-weighted mean.
 *
 * Each tet's P is read back from the corner forces it has just written,
 * H = -V0 P Dm^-T, so P = -(1/V0) sum_j h_j (X_j - X_0)^T over corners 1..3:
 * the tets' pass is unchanged. Every sum runs in a fixed order, in parallel
 * over independent outputs: the same bits on any thread count.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

enum { AMPLIFICATION_MAX = 5 };

/* Solves the 4x4 symmetric system M y = e_0 by Cholesky; 0 if M is not
 * safely positive definite (a pivot below tol of the first). */
static int solve_normal_equations(double M[4][4], double y[4])
{
  double L[4][4] = {{0}};
  for (int i = 0; i < 4; i++)
    for (int j = 0; j <= i; j++) {
      double sum = M[i][j];
      for (int k = 0; k < j; k++) sum -= L[i][k] * L[j][k];
      if (i == j) {
        if (!(sum > 1e-8 * M[0][0])) return 0;
        L[i][i] = sqrt(sum);
      } else {
        L[i][j] = sum / L[j][j];
      }
    }
  double z[4];
  for (int i = 0; i < 4; i++) {
    double sum = i == 0 ? 1 : 0;
    for (int k = 0; k < i; k++) sum -= L[i][k] * z[k];
    z[i] = sum / L[i][i];
  }
  for (int i = 3; i >= 0; i--) {
    double sum = z[i];
    for (int k = i + 1; k < 4; k++) sum -= L[k][i] * y[k];
    y[i] = sum / L[i][i];
  }
  return 1;
}

static void centroid(const fdem_model *m, int64_t t, double c[3])
{
  c[0] = c[1] = c[2] = 0;
  for (int k = 0; k < 4; k++) {
    int64_t n = m->tet[4 * t + k];
    c[0] += 0.25 * m->x0[n], c[1] += 0.25 * m->y0[n], c[2] += 0.25 * m->z0[n];
  }
}

/* The fit's weights for a vertex at X over the patch tets[0..count) (model
 * tet ids); 0 if the patch cannot carry a linear fit (too few tets,
 * centroids nearly coplanar, weights that would amplify noise). */
static int fit_weights(const fdem_sim *s, const double X[3], const int64_t *tets, int64_t count, double *w)
{
  const fdem_model *m = s->model;
  const double *vol = s->tc.volume0;
  double reach = 0, total = 0;
  for (int64_t i = 0; i < count; i++) {
    double c[3];
    centroid(m, tets[i], c);
    reach = fmax(reach, sqrt((c[0] - X[0]) * (c[0] - X[0]) + (c[1] - X[1]) * (c[1] - X[1]) + (c[2] - X[2]) * (c[2] - X[2])));
    total += vol[tets[i]];
  }
  if (count < 4 || !(reach > 0)) return 0;
  double M[4][4] = {{0}}, y[4], b[4];
  for (int64_t i = 0; i < count; i++) {
    double c[3];
    centroid(m, tets[i], c);
    b[0] = 1;
    for (int d = 0; d < 3; d++) b[d + 1] = (c[d] - X[d]) / reach;
    for (int r = 0; r < 4; r++)
      for (int e = 0; e < 4; e++) M[r][e] += vol[tets[i]] / total * b[r] * b[e];
  }
  if (!solve_normal_equations(M, y)) return 0;
  double amplification = 0;
  for (int64_t i = 0; i < count; i++) {
    double c[3];
    centroid(m, tets[i], c);
    double wi = y[0];
    for (int d = 0; d < 3; d++) wi += y[d + 1] * (c[d] - X[d]) / reach;
    w[i] = vol[tets[i]] / total * wi;
    amplification += fabs(w[i]);
  }
  return amplification <= AMPLIFICATION_MAX;
}

/* Growable arrays of the patches, built once. */
typedef struct patch_list {
  int64_t n, cap, *tet;
  double *w;
} patch_list;

static int patch_push(patch_list *p, int64_t t, double w)
{
  if (p->n == p->cap) {
    int64_t cap = p->cap ? 2 * p->cap : 1024;
    int64_t *nt = realloc(p->tet, (size_t)cap * sizeof *nt);
    if (nt) p->tet = nt;
    double *nw = realloc(p->w, (size_t)cap * sizeof *nw);
    if (nw) p->w = nw;
    if (!nt || !nw) return 0;
    p->cap = cap;
  }
  p->tet[p->n] = t, p->w[p->n++] = w;
  return 1;
}

/* Vertex v's patch: the tets at it (one ring), else those that share a
 * vertex with them (two rings: a vertex on a face or edge of the model has
 * too few tets on one side to fit a plane), else the one ring's volume
 * mean. Tets in increasing order. */
static int build_patch(const fdem_sim *s, int64_t mesh_node, const double X[3], const int64_t *node_tet_start,
                       const int64_t *node_tet, int64_t *stamp, int64_t *scratch, double *w, patch_list *out)
{
  const fdem_model *m = s->model;
  const int64_t *ring = &node_tet[node_tet_start[mesh_node]];
  int64_t n1 = node_tet_start[mesh_node + 1] - node_tet_start[mesh_node], n = 0;
  if (fit_weights(s, X, ring, n1, w)) {
    for (int64_t i = 0; i < n1; i++)
      if (!patch_push(out, ring[i], w[i])) return 0;
    return 1;
  }
  for (int64_t i = 0; i < n1; i++)
    for (int k = 0; k < 4; k++) {
      int64_t q = m->node_origin[m->tet[4 * ring[i] + k]];
      for (int64_t j = node_tet_start[q]; j < node_tet_start[q + 1]; j++)
        if (stamp[node_tet[j]] != mesh_node) stamp[node_tet[j]] = mesh_node, scratch[n++] = node_tet[j];
    }
  for (int64_t i = 0; i < n; i++) stamp[scratch[i]] = -1;
  sort_indices(scratch, n);
  if (fit_weights(s, X, scratch, n, w)) {
    for (int64_t i = 0; i < n; i++)
      if (!patch_push(out, scratch[i], w[i])) return 0;
    return 1;
  }
  double total = 0;
  for (int64_t i = 0; i < n1; i++) total += s->tc.volume0[ring[i]];
  for (int64_t i = 0; i < n1; i++)
    if (!patch_push(out, ring[i], s->tc.volume0[ring[i]] / total)) return 0;
  return 1;
}

fdem_status recovery_init(fdem_sim *s, fdem_error *err)
{
  insertion_state *in = &s->ins;
  const fdem_model *m = s->model;
  const int64_t nc = s->n_cracks, nt = s->n_tets;
  int64_t n_mesh = 0;
  for (int64_t n = 0; n < s->n_nodes; n++) n_mesh = m->node_origin[n] + 1 > n_mesh ? m->node_origin[n] + 1 : n_mesh;
  patch_list patches = {0};
  int32_t *vertex_of = malloc((size_t)(n_mesh > 0 ? n_mesh : 1) * sizeof *vertex_of);
  int32_t *tet_of = malloc((size_t)(nt > 0 ? nt : 1) * sizeof *tet_of);
  int64_t *node_tet_start = calloc((size_t)n_mesh + 1, sizeof *node_tet_start);
  int64_t *node_tet = malloc((size_t)(4 * nt + 1) * sizeof *node_tet);
  int64_t *stamp = malloc((size_t)(nt > 0 ? nt : 1) * sizeof *stamp);
  int64_t *scratch = malloc((size_t)(nt > 0 ? nt : 1) * sizeof *scratch);
  double *w = malloc((size_t)(nt > 0 ? nt : 1) * sizeof *w);
  in->face_vertex = malloc((size_t)(3 * nc + 1) * sizeof *in->face_vertex);
  in->face_normal0 = malloc((size_t)(3 * nc + 1) * sizeof *in->face_normal0);
  in->vertex_quiet = malloc((size_t)(nc + 1) * sizeof *in->vertex_quiet);
  if (!vertex_of || !tet_of || !node_tet_start || !node_tet || !stamp || !scratch || !w || !in->face_vertex ||
      !in->face_normal0 || !in->vertex_quiet)
    goto oom;
  for (int64_t v = 0; v < n_mesh; v++) vertex_of[v] = -1;
  /* The vertices: mesh nodes of dormant faces, numbered in face order. */
  int64_t nv = 0;
  for (int64_t c = 0; c < nc; c++)
    for (int k = 0; in->dormant[c] && k < 3; k++) {
      int64_t v = m->node_origin[m->cracks[c].node[0][k]];
      if (vertex_of[v] < 0) vertex_of[v] = (int32_t)nv++;
      in->face_vertex[3 * c + k] = vertex_of[v];
    }
  in->n_rec_vertices = nv;
  in->rec_vertex_node = malloc((size_t)(nv + 1) * sizeof *in->rec_vertex_node);
  in->rec_start = calloc((size_t)nv + 1, sizeof *in->rec_start);
  if (!in->rec_vertex_node || !in->rec_start) goto oom;
  for (int64_t n = 0; n < s->n_nodes; n++) {
    int32_t v = vertex_of[m->node_origin[n]];
    if (v >= 0) in->rec_vertex_node[v] = n; /* any copy: all have the vertex's reference position */
  }
  /* The tets at each mesh node (CSR, increasing tet order). */
  for (int64_t t = 0; t < nt; t++)
    for (int k = 0; k < 4; k++) node_tet_start[m->node_origin[m->tet[4 * t + k]] + 1]++;
  for (int64_t v = 0; v < n_mesh; v++) node_tet_start[v + 1] += node_tet_start[v];
  {
    int64_t *fill = malloc((size_t)(n_mesh > 0 ? n_mesh : 1) * sizeof *fill);
    if (!fill) goto oom;
    memcpy(fill, node_tet_start, (size_t)n_mesh * sizeof *fill);
    for (int64_t t = 0; t < nt; t++)
      for (int k = 0; k < 4; k++) node_tet[fill[m->node_origin[m->tet[4 * t + k]]]++] = t;
    free(fill);
  }
  for (int64_t t = 0; t < nt; t++) stamp[t] = -1;
  for (int64_t v = 0; v < nv; v++) {
    int64_t n = in->rec_vertex_node[v];
    double X[3] = {m->x0[n], m->y0[n], m->z0[n]};
    if (!build_patch(s, m->node_origin[n], X, node_tet_start, node_tet, stamp, scratch, w, &patches)) goto oom;
    in->rec_start[v + 1] = patches.n;
  }
  /* The recovery tets: those in any patch, in tet order. */
  for (int64_t t = 0; t < nt; t++) tet_of[t] = -1;
  for (int64_t j = 0; j < patches.n; j++) tet_of[patches.tet[j]] = 0;
  int64_t ntet = 0;
  for (int64_t t = 0; t < nt; t++)
    if (tet_of[t] == 0) tet_of[t] = (int32_t)ntet++;
  in->n_rec_tets = ntet;
  in->rec_tet = malloc((size_t)(ntet + 1) * sizeof *in->rec_tet);
  in->rec_edges = malloc((size_t)(9 * ntet + 1) * sizeof *in->rec_edges);
  in->rec_tet_stress = malloc((size_t)(9 * ntet + 1) * sizeof *in->rec_tet_stress);
  in->rec_vertex_stress = malloc((size_t)(9 * nv + 1) * sizeof *in->rec_vertex_stress);
  in->rec_vertex_norm2 = malloc((size_t)(nv + 1) * sizeof *in->rec_vertex_norm2);
  in->rec_entry_tet = malloc((size_t)(patches.n + 1) * sizeof *in->rec_entry_tet);
  if (!in->rec_tet || !in->rec_edges || !in->rec_tet_stress || !in->rec_vertex_stress || !in->rec_vertex_norm2 ||
      !in->rec_entry_tet)
    goto oom;
  for (int64_t t = 0; t < nt; t++) {
    if (tet_of[t] < 0) continue;
    int32_t i = tet_of[t];
    in->rec_tet[i] = t;
    const int64_t *nd = &m->tet[4 * t];
    double inv_v = 1 / s->tc.volume0[t];
    for (int j = 0; j < 3; j++) {
      double *e = &in->rec_edges[9 * i + 3 * j];
      e[0] = (m->x0[nd[j + 1]] - m->x0[nd[0]]) * inv_v;
      e[1] = (m->y0[nd[j + 1]] - m->y0[nd[0]]) * inv_v;
      e[2] = (m->z0[nd[j + 1]] - m->z0[nd[0]]) * inv_v;
    }
  }
  for (int64_t j = 0; j < patches.n; j++) in->rec_entry_tet[j] = tet_of[patches.tet[j]];
  in->rec_weight = patches.w; /* handed over */
  patches.w = NULL;
  /* Each face's reference unit normal from side 0 to side 1 (the current
   * normal's orientation, face_traction), and the bound below which no
   * vertex stress can reach the threshold (|P N| <= |P|_F). */
  for (int64_t c = 0; c < nc; c++) {
    const int64_t *nd = m->cracks[c].node[0];
    double u[3] = {m->x0[nd[1]] - m->x0[nd[0]], m->y0[nd[1]] - m->y0[nd[0]], m->z0[nd[1]] - m->z0[nd[0]]};
    double v[3] = {m->x0[nd[2]] - m->x0[nd[0]], m->y0[nd[2]] - m->y0[nd[0]], m->z0[nd[2]] - m->z0[nd[0]]};
    double *N = &in->face_normal0[3 * c];
    N[0] = u[1] * v[2] - u[2] * v[1], N[1] = u[2] * v[0] - u[0] * v[2], N[2] = u[0] * v[1] - u[1] * v[0];
    double inv = 1 / sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
    for (int d = 0; d < 3; d++) N[d] *= inv;
    double b = in->threshold * fmin(s->crack_par[c].f_t, s->crack_par[c].c);
    in->vertex_quiet[c] = b * b;
  }
  fdem_status st = FDEM_OK;
  if (0) {
  oom:
    st = fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for adaptive insertion's stress recovery");
  }
  free(vertex_of), free(tet_of), free(node_tet_start), free(node_tet), free(stamp), free(scratch), free(w);
  free(patches.tet), free(patches.w);
  return st;
}

void recovery_free(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  void *p[] = {in->face_vertex, in->face_normal0, in->vertex_quiet, in->rec_vertex_node, in->rec_start,
               in->rec_tet, in->rec_edges, in->rec_tet_stress, in->rec_vertex_stress, in->rec_vertex_norm2,
               in->rec_entry_tet, in->rec_weight};
  for (size_t i = 0; i < sizeof p / sizeof *p; i++) free(p[i]);
}

/* The tets' P from their corner forces, then each vertex's fit. */
void recovery_update(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  const int64_t ntet = in->n_rec_tets, nv = in->n_rec_vertices;
  /* Over MPI ranks, the vertices a rank owns and their patches' tets only (rank_insertion.c). */
  const uint8_t *tet_here = s->rank ? s->rank->rec_tet_here : NULL, *vertex_here = s->rank ? s->rank->rec_vertex_here : NULL;
#pragma omp parallel for schedule(static)
  for (int64_t i = 0; i < ntet; i++) {
    if (tet_here && !tet_here[i]) continue;
    const double *h = &s->corner_force[12 * in->rec_tet[i] + 3], *e = &in->rec_edges[9 * i];
    double *P = &in->rec_tet_stress[9 * i];
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++) P[3 * a + b] = -(h[a] * e[b] + h[3 + a] * e[3 + b] + h[6 + a] * e[6 + b]);
  }
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < nv; v++) {
    if (vertex_here && !vertex_here[v]) continue;
    double P[9] = {0};
    for (int64_t j = in->rec_start[v]; j < in->rec_start[v + 1]; j++) {
      const double *Pt = &in->rec_tet_stress[9 * (int64_t)in->rec_entry_tet[j]], w = in->rec_weight[j];
      for (int k = 0; k < 9; k++) P[k] += w * Pt[k];
    }
    double norm2 = 0;
    for (int k = 0; k < 9; k++) in->rec_vertex_stress[9 * v + k] = P[k], norm2 += P[k] * P[k];
    in->rec_vertex_norm2[v] = norm2;
  }
}
