/* Domain decomposition of a model: METIS over the tets' face graph, node
 * ownership by mesh node, and each rank's ghost elements and ghost nodes
 * (fdem/partition.h, docs/scaling.md). */
#include "fdem/partition.h"

#include <math.h>
#include <metis.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h" /* SUM_BLOCK, SUM_BLOCK_NODES: the blocks the block method keeps whole */

#define FDEM_STR_(x) #x
#define FDEM_STR(x) FDEM_STR_(x)

/* Work weights in nanoseconds of one thread, from `fdem bench` on the seed
 * mesh (docs/performance.md, 2026-12-22, one thread, initial insertion: tets
 * 6.4 ms for 203,408, crack elements 8.7 ms for 215,205, nodes 5.6 ms for
 * 444,457; adaptive insertion's check of a dormant face 1.7 ms for 215,205).
 * A crack element's cost is split between its two tets, a node's between
 * the tets at its mesh node. */
#define NS_TET 31.5
#define NS_CRACK 40.4
#define NS_DORMANT_FACE 7.9
#define NS_NODE 12.6

typedef struct {
  int64_t v[3]; /* sorted mesh node ids */
  int64_t tet;
} face_entry;

static int cmp_face_entry(const void *a, const void *b)
{
  const face_entry *x = a, *y = b;
  for (int k = 0; k < 3; k++)
    if (x->v[k] != y->v[k]) return x->v[k] < y->v[k] ? -1 : 1;
  return (x->tet > y->tet) - (x->tet < y->tet);
}

static int cmp_u64(const void *a, const void *b)
{
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return (x > y) - (x < y);
}

static int64_t mesh_node_count(const fdem_model *m)
{
  int64_t n = 0;
  for (int64_t i = 0; i < m->n_nodes; i++) n = m->node_origin[i] + 1 > n ? m->node_origin[i] + 1 : n;
  return n;
}

/* A node's cost falls on its tets: with initial insertion every copy is
 * stepped, with adaptive insertion a mesh node's group moves as one node
 * (its leader) until its faces are released. */
static fdem_status tet_weights(const fdem_model *m, int adaptive, int64_t *w, fdem_error *err)
{
  const int64_t nt = m->n_tets, nv = adaptive ? mesh_node_count(m) : m->n_nodes;
  const int64_t *origin = adaptive ? m->node_origin : NULL;
  int32_t *at_node = calloc((size_t)nv + 1, sizeof *at_node), *crack_faces = calloc((size_t)nt + 1, sizeof *crack_faces);
  double *live_faces = calloc((size_t)nt + 1, sizeof *live_faces);
  if (!at_node || !crack_faces || !live_faces) {
    free(at_node), free(crack_faces), free(live_faces);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the partition's weights");
  }
  for (int64_t i = 0; i < 4 * nt; i++) at_node[origin ? origin[m->tet[i]] : m->tet[i]]++;
  for (int64_t c = 0; c < m->n_cracks; c++) {
    /* Planes (initial cracks, joints) are elements from the start in either mode. */
    int live = !adaptive || m->cracks[c].initial >= 0;
    for (int k = 0; k < 2; k++) crack_faces[m->cracks[c].tet[k]]++, live_faces[m->cracks[c].tet[k]] += live;
  }
  for (int64_t t = 0; t < nt; t++) {
    double ns = NS_TET + 0.5 * NS_CRACK * live_faces[t] + 0.5 * NS_DORMANT_FACE * (crack_faces[t] - live_faces[t]);
    for (int k = 0; k < 4; k++) {
      int64_t n = m->tet[4 * t + k];
      ns += NS_NODE / at_node[origin ? origin[n] : n];
    }
    w[t] = llround(ns);
  }
  free(at_node), free(crack_faces), free(live_faces);
  return FDEM_OK;
}

/* The tets' face graph in METIS's compressed rows: tets sharing a mesh
 * face, glued or across a crack element. */
static fdem_status face_graph(const fdem_model *m, idx_t **xadj_out, idx_t **adj_out, fdem_error *err)
{
  const int64_t nt = m->n_tets, nf = 4 * nt;
  if (nt < 1) return fdem_fail(err, FDEM_ERR_TOPOLOGY, "the model has no tets to partition");
  face_entry *f = malloc((size_t)nf * sizeof *f);
  idx_t *xadj = calloc((size_t)nt + 1, sizeof *xadj), *adj = NULL;
  if (!f || !xadj) goto oom;
  for (int64_t i = 0; i < nf; i++) {
    int64_t t = i / 4, *v = f[i].v;
    for (int k = 0; k < 3; k++) v[k] = m->node_origin[m->tet[4 * t + fdem_tet_face_corners[i % 4][k]]];
    for (int a = 0; a < 2; a++) /* sort the three */
      for (int b = 0; b < 2 - a; b++)
        if (v[b] > v[b + 1]) {
          int64_t tmp = v[b];
          v[b] = v[b + 1], v[b + 1] = tmp;
        }
    f[i].tet = t;
  }
  qsort(f, (size_t)nf, sizeof *f, cmp_face_entry);
  for (int64_t i = 0; i + 1 < nf; i++)
    if (!memcmp(f[i].v, f[i + 1].v, sizeof f[i].v)) xadj[f[i].tet + 1]++, xadj[f[i + 1].tet + 1]++, i++;
  for (int64_t t = 0; t < nt; t++) xadj[t + 1] += xadj[t];
  adj = malloc((size_t)(xadj[nt] + 1) * sizeof *adj);
  idx_t *fill = malloc((size_t)(nt + 1) * sizeof *fill);
  if (!adj || !fill) {
    free(fill);
    goto oom;
  }
  for (int64_t t = 0; t < nt; t++) fill[t] = xadj[t];
  for (int64_t i = 0; i + 1 < nf; i++)
    if (!memcmp(f[i].v, f[i + 1].v, sizeof f[i].v)) {
      adj[fill[f[i].tet]++] = (idx_t)f[i + 1].tet, adj[fill[f[i + 1].tet]++] = (idx_t)f[i].tet;
      i++;
    }
  free(fill);
  free(f);
  *xadj_out = xadj, *adj_out = adj;
  return FDEM_OK;
oom:
  free(f), free(xadj), free(adj);
  return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the tets' face graph");
}

static fdem_status cut_tets(const fdem_model *m, int parts, const int64_t *w, int32_t *tet_part, int64_t *edge_cut,
                            fdem_error *err)
{
  const int64_t nt = m->n_tets;
  if (parts == 1) {
    memset(tet_part, 0, (size_t)nt * sizeof *tet_part);
    *edge_cut = 0;
    return FDEM_OK;
  }
  idx_t *xadj = NULL, *adj = NULL;
  fdem_status st = face_graph(m, &xadj, &adj, err);
  if (st != FDEM_OK) return st;
  idx_t *vw = malloc((size_t)nt * sizeof *vw), *part = malloc((size_t)nt * sizeof *part);
  if (!vw || !part) {
    free(xadj), free(adj), free(vw), free(part);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the partition");
  }
  /* METIS's weights are 32-bit and it scales their sum by its tolerance:
   * past 2^30 in all they are divided down (rounding up, so none is 0). */
  int64_t total = 0;
  for (int64_t t = 0; t < nt; t++) total += w[t];
  int64_t scale = total / ((int64_t)1 << 30) + 1;
  for (int64_t t = 0; t < nt; t++) vw[t] = (idx_t)((w[t] + scale - 1) / scale);
  idx_t options[METIS_NOPTIONS], n = (idx_t)nt, ncon = 1, np = parts, cut = 0;
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = 1; /* METIS's own generator, seeded: the same partition every time */
  options[METIS_OPTION_NUMBERING] = 0;
  int rc = METIS_PartGraphKway(&n, &ncon, xadj, adj, vw, NULL, NULL, &np, NULL, NULL, options, &cut, part);
  if (rc == METIS_OK)
    for (int64_t t = 0; t < nt; t++) tet_part[t] = (int32_t)part[t];
  *edge_cut = cut;
  free(xadj), free(adj), free(vw), free(part);
  if (rc != METIS_OK)
    return fdem_fail(err, rc == METIS_ERROR_MEMORY ? FDEM_ERR_NOMEM : FDEM_ERR_INTERNAL,
                     "METIS could not cut %lld tets into %d parts (code %d)", (long long)nt, parts, rc);
  return FDEM_OK;
}

/* Every copy of a mesh node goes to the rank that owns most of the tets at
 * it (the lowest such rank on a tie): the fewest of its tets are then
 * computed a second time as ghosts. */
static fdem_status own_nodes(const fdem_model *m, const int32_t *tet_part, int32_t *node_part, fdem_error *err)
{
  const int64_t nv = mesh_node_count(m), nc = 4 * m->n_tets;
  int64_t *start = calloc((size_t)nv + 2, sizeof *start);
  int32_t *rank_at = malloc((size_t)(nc + 1) * sizeof *rank_at), *owner = malloc((size_t)(nv + 1) * sizeof *owner);
  if (!start || !rank_at || !owner) {
    free(start), free(rank_at), free(owner);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the node owners");
  }
  for (int64_t i = 0; i < nc; i++) start[m->node_origin[m->tet[i]] + 2]++;
  for (int64_t v = 0; v < nv; v++) start[v + 2] += start[v + 1];
  for (int64_t i = 0; i < nc; i++) rank_at[start[m->node_origin[m->tet[i]] + 1]++] = tet_part[i / 4];
  for (int64_t v = 0; v < nv; v++) { /* the tets at v: rank_at[start[v] .. start[v + 1]) */
    int32_t best = -1;
    int64_t best_count = 0;
    for (int64_t i = start[v]; i < start[v + 1]; i++) {
      int64_t count = 0;
      for (int64_t j = start[v]; j < start[v + 1]; j++) count += rank_at[j] == rank_at[i];
      if (count > best_count || (count == best_count && rank_at[i] < best)) best = rank_at[i], best_count = count;
    }
    owner[v] = best;
  }
  for (int64_t n = 0; n < m->n_nodes; n++) node_part[n] = owner[m->node_origin[n]];
  free(start), free(rank_at), free(owner);
  return FDEM_OK;
}

/* The ranks an element is computed on: those of its nodes, and `extra` (the
 * owner of its sum block with the block method; -1: none). */
static int element_ranks(const int64_t *nodes, int count, const int32_t *node_part, int32_t extra, int32_t ranks[7])
{
  int nr = 0;
  if (extra >= 0) ranks[nr++] = extra;
  for (int k = 0; k < count; k++) {
    int32_t r = node_part[nodes[k]], seen = 0;
    for (int j = 0; j < nr; j++) seen |= ranks[j] == r;
    if (!seen) ranks[nr++] = r;
  }
  return nr;
}

/* Adds (rank, node) for every node of an element that a rank computing it
 * does not own; counts the element on each. */
static int64_t element_ghosts(const int64_t *nodes, int count, const int32_t *node_part, int32_t extra, int64_t *local,
                              uint64_t *pairs, int64_t np)
{
  int32_t ranks[7];
  int nr = element_ranks(nodes, count, node_part, extra, ranks);
  for (int j = 0; j < nr; j++) {
    local[ranks[j]]++;
    if (nr > 1)
      for (int k = 0; k < count; k++)
        if (node_part[nodes[k]] != ranks[j]) pairs[np++] = (uint64_t)ranks[j] << 48 | (uint64_t)nodes[k];
  }
  return np;
}

/* tet_extra / crack_extra: per element, a further rank that computes it
 * (its sum block's owner with the block method), or NULL. */
static fdem_status count_ghosts(const fdem_model *m, int adaptive, fdem_partition *p, const int32_t *tet_extra,
                                const int32_t *crack_extra, fdem_error *err)
{
  /* An element adds at most count pairs for each of at most count + 1 ranks. */
  int64_t cap = 20 * m->n_tets + 42 * m->n_cracks + 1, np = 0;
  uint64_t *pairs = malloc((size_t)cap * sizeof *pairs);
  int64_t *tets = calloc((size_t)p->parts, sizeof *tets), *cracks = calloc((size_t)p->parts, sizeof *cracks);
  int32_t *mark = malloc((size_t)p->parts * sizeof *mark);
  if (!pairs || !tets || !cracks || !mark) {
    free(pairs), free(tets), free(cracks), free(mark);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory counting ghost nodes");
  }
  for (int64_t t = 0; t < m->n_tets; t++)
    np = element_ghosts(&m->tet[4 * t], 4, p->node_part, tet_extra ? tet_extra[t] : -1, tets, pairs, np);
  for (int r = 0; r < p->parts; r++) p->part[r].work_ns = NS_TET * (double)tets[r];
  for (int64_t c = 0; c < m->n_cracks; c++) {
    int32_t ranks[7], extra = crack_extra ? crack_extra[c] : -1;
    int nr = element_ranks(&m->cracks[c].node[0][0], 6, p->node_part, extra, ranks);
    double ns = !adaptive || m->cracks[c].initial >= 0 ? NS_CRACK : NS_DORMANT_FACE;
    for (int j = 0; j < nr; j++) p->part[ranks[j]].work_ns += ns;
    np = element_ghosts(&m->cracks[c].node[0][0], 6, p->node_part, extra, cracks, pairs, np);
  }
  qsort(pairs, (size_t)np, sizeof *pairs, cmp_u64);
  for (int r = 0; r < p->parts; r++) mark[r] = -1;
  int64_t nu = 0;
  for (int64_t i = 0; i < np; i++) {
    if (i > 0 && pairs[i] == pairs[i - 1]) continue;
    pairs[nu++] = pairs[i]; /* kept, unique, for the mesh-node count below */
    int32_t r = (int32_t)(pairs[i] >> 48), s = p->node_part[pairs[i] & ((1ULL << 48) - 1)];
    p->part[r].ghost_nodes++;
    p->part[s].sent_nodes++;
    if (mark[s] != r) mark[s] = r, p->part[r].neighbours++;
  }
  for (int64_t i = 0; i < nu; i++) pairs[i] = (pairs[i] >> 48) << 48 | (uint64_t)m->node_origin[pairs[i] & ((1ULL << 48) - 1)];
  qsort(pairs, (size_t)nu, sizeof *pairs, cmp_u64);
  for (int64_t i = 0; i < nu; i++)
    if (i == 0 || pairs[i] != pairs[i - 1]) p->part[pairs[i] >> 48].ghost_mesh_nodes++;
  for (int r = 0; r < p->parts; r++) p->part[r].local_tets = tets[r], p->part[r].local_cracks = cracks[r];
  free(pairs), free(tets), free(cracks), free(mark);
  return FDEM_OK;
}

/* Owned nodes counted as mesh nodes: what a rank steps with adaptive
 * insertion while every group is whole (one leader per mesh node). A mesh
 * node counts on every rank that owns a copy of it (one, with METIS). */
static fdem_status count_mesh_nodes(const fdem_model *m, fdem_partition *p, fdem_error *err)
{
  uint64_t *pairs = malloc((size_t)(m->n_nodes + 1) * sizeof *pairs);
  if (!pairs) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory counting mesh nodes");
  for (int64_t n = 0; n < m->n_nodes; n++) pairs[n] = (uint64_t)p->node_part[n] << 48 | (uint64_t)m->node_origin[n];
  qsort(pairs, (size_t)m->n_nodes, sizeof *pairs, cmp_u64);
  for (int64_t i = 0; i < m->n_nodes; i++)
    if (i == 0 || pairs[i] != pairs[i - 1]) p->part[pairs[i] >> 48].owned_mesh_nodes++;
  free(pairs);
  return FDEM_OK;
}

/* The sum blocks' owners with the block method: each tet is in its block's
 * rank (tet_part), each crack element's block goes to the rank that owns most
 * of its elements' first tets, each node block (the model's: with adaptive
 * insertion every copy of a mesh node is in one) to the rank that owns most
 * of the tet corners at its nodes (the lowest on a tie), whole. */
static fdem_status own_blocks(const fdem_model *m, int parts, const int32_t *tet_part, int32_t *node_part,
                              int32_t *crack_part, fdem_error *err)
{
  const int64_t nnb = m->n_node_blocks, *bs = m->node_block_start, ncb = (m->n_cracks + SUM_BLOCK - 1) / SUM_BLOCK;
  const int64_t most = nnb > ncb ? nnb : ncb;
  int64_t *count = calloc((size_t)(most * parts + 1), sizeof *count);
  int64_t *block = malloc((size_t)(m->n_nodes + 1) * sizeof *block);
  if (!count || !block) {
    free(count), free(block);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the block owners");
  }
  for (int64_t b = 0; b < nnb; b++)
    for (int64_t n = bs[b]; n < bs[b + 1]; n++) block[n] = b;
  for (int64_t i = 0; i < 4 * m->n_tets; i++) count[block[m->tet[i]] * parts + tet_part[i / 4]]++;
  free(block);
  for (int64_t b = 0; b < nnb; b++) {
    int32_t best = 0;
    for (int r = 1; r < parts; r++) best = count[b * parts + r] > count[b * parts + best] ? r : best;
    for (int64_t n = bs[b]; n < bs[b + 1]; n++) node_part[n] = best;
  }
  memset(count, 0, (size_t)(most * parts) * sizeof *count);
  for (int64_t c = 0; c < m->n_cracks; c++) count[c / SUM_BLOCK * parts + tet_part[m->cracks[c].tet[0]]]++;
  for (int64_t b = 0; b < ncb; b++) {
    int32_t best = 0;
    for (int r = 1; r < parts; r++) best = count[b * parts + r] > count[b * parts + best] ? r : best;
    for (int64_t c = b * SUM_BLOCK; c < m->n_cracks && c < (b + 1) * SUM_BLOCK; c++) crack_part[c] = best;
  }
  free(count);
  return FDEM_OK;
}

/* Contiguous runs of whole tet blocks along the tets' Z-order, a run's
 * weight as near its share as block boundaries allow: a block goes to the
 * rank in whose share its middle falls. */
static void cut_blocks(const fdem_model *m, int parts, const int64_t *w, int32_t *tet_part)
{
  int64_t total = 0, before = 0;
  for (int64_t t = 0; t < m->n_tets; t++) total += w[t];
  for (int64_t b = 0; b * SUM_BLOCK < m->n_tets; b++) {
    int64_t end = (b + 1) * SUM_BLOCK < m->n_tets ? (b + 1) * SUM_BLOCK : m->n_tets, bw = 0;
    for (int64_t t = b * SUM_BLOCK; t < end; t++) bw += w[t];
    double mid = ((double)before + 0.5 * (double)bw) / (double)(total > 0 ? total : 1);
    int32_t r = (int32_t)(mid * parts);
    r = r < parts ? r : parts - 1;
    for (int64_t t = b * SUM_BLOCK; t < end; t++) tet_part[t] = r;
    before += bw;
  }
}

/* The tet blocks to ranks by METIS over the blocks' graph: whole blocks, as
 * the block cut, placed by the faces they share rather than along the curve.
 * A rank METIS leaves empty is refused (the caller falls back). */
static fdem_status cut_block_graph(const fdem_model *m, int parts, const int64_t *w, int32_t *tet_part, int *empty,
                                   fdem_error *err)
{
  const int64_t nt = m->n_tets, nb = (nt + SUM_BLOCK - 1) / SUM_BLOCK;
  idx_t *xadj = NULL, *adj = NULL;
  fdem_status st = face_graph(m, &xadj, &adj, err);
  if (st != FDEM_OK) return st;
  /* Block pairs across the tets' faces, each face once from each side. */
  int64_t n_pairs = 0;
  uint64_t *pair = malloc((size_t)(xadj[nt] + 1) * sizeof *pair);
  idx_t *bx = calloc((size_t)nb + 1, sizeof *bx), *badj = NULL, *bew = NULL, *bvw = calloc((size_t)nb + 1, sizeof *bvw);
  idx_t *part = malloc((size_t)(nb + 1) * sizeof *part);
  if (!pair || !bx || !bvw || !part) goto oom;
  for (int64_t t = 0; t < nt; t++)
    for (idx_t k = xadj[t]; k < xadj[t + 1]; k++) {
      uint64_t a = (uint64_t)(t / SUM_BLOCK), b = (uint64_t)(adj[k] / SUM_BLOCK);
      if (a != b) pair[n_pairs++] = a << 32 | b;
    }
  qsort(pair, (size_t)n_pairs, sizeof *pair, cmp_u64);
  int64_t n_edges = 0;
  for (int64_t i = 0; i < n_pairs; i++) n_edges += i == 0 || pair[i] != pair[i - 1];
  badj = malloc((size_t)(n_edges + 1) * sizeof *badj), bew = malloc((size_t)(n_edges + 1) * sizeof *bew);
  if (!badj || !bew) goto oom;
  int64_t e = -1;
  for (int64_t i = 0; i < n_pairs; i++) {
    if (i == 0 || pair[i] != pair[i - 1]) {
      badj[++e] = (idx_t)(pair[i] & 0xffffffffu), bew[e] = 0;
      bx[(pair[i] >> 32) + 1]++;
    }
    bew[e]++;
  }
  for (int64_t b = 0; b < nb; b++) bx[b + 1] += bx[b];
  int64_t total = 0;
  for (int64_t t = 0; t < nt; t++) total += w[t];
  int64_t scale = total / ((int64_t)1 << 30) + 1;
  for (int64_t t = 0; t < nt; t++) bvw[t / SUM_BLOCK] += (idx_t)((w[t] + scale - 1) / scale);
  idx_t options[METIS_NOPTIONS], n = (idx_t)nb, ncon = 1, np = parts, cut = 0;
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = 1;
  options[METIS_OPTION_NUMBERING] = 0;
  int rc = parts == 1 ? METIS_OK : METIS_PartGraphKway(&n, &ncon, bx, badj, bvw, NULL, bew, &np, NULL, NULL, options, &cut, part);
  if (parts == 1) memset(part, 0, (size_t)nb * sizeof *part);
  if (rc == METIS_OK) {
    int64_t *count = calloc((size_t)parts, sizeof *count);
    if (!count) goto oom;
    for (int64_t b = 0; b < nb; b++) count[part[b]]++;
    *empty = 0;
    for (int r = 0; r < parts; r++) *empty |= count[r] == 0;
    free(count);
    for (int64_t t = 0; t < nt; t++) tet_part[t] = (int32_t)part[t / SUM_BLOCK];
  }
  free(xadj), free(adj), free(pair), free(bx), free(badj), free(bew), free(bvw), free(part);
  if (rc != METIS_OK)
    return fdem_fail(err, rc == METIS_ERROR_MEMORY ? FDEM_ERR_NOMEM : FDEM_ERR_INTERNAL,
                     "METIS could not cut %lld blocks into %d parts (code %d)", (long long)nb, parts, rc);
  return FDEM_OK;
oom:
  free(xadj), free(adj), free(pair), free(bx), free(badj), free(bew), free(bvw), free(part);
  return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the blocks' graph");
}

static int64_t count_edge_cut(const fdem_model *m, const int32_t *tet_part, fdem_error *err, fdem_status *st)
{
  idx_t *xadj = NULL, *adj = NULL;
  *st = face_graph(m, &xadj, &adj, err);
  if (*st != FDEM_OK) return 0;
  int64_t cut = 0;
  for (int64_t t = 0; t < m->n_tets; t++)
    for (idx_t k = xadj[t]; k < xadj[t + 1]; k++) cut += adj[k] > t && tet_part[adj[k]] != tet_part[t];
  free(xadj), free(adj);
  return cut;
}

fdem_status fdem_partition_build_method(const fdem_model *m, int parts, int adaptive, fdem_partition_method method,
                                        fdem_partition *out, fdem_error *err)
{
  memset(out, 0, sizeof *out);
  const int64_t tet_blocks = (m->n_tets + SUM_BLOCK - 1) / SUM_BLOCK;
  const int whole = method == FDEM_PARTITION_BLOCKS || method == FDEM_PARTITION_METIS_BLOCKS;
  const int64_t most_parts = whole ? tet_blocks : m->n_tets;
  if (parts < 1 || parts > FDEM_MAX_PARTS || parts > most_parts)
    return fdem_fail(err, FDEM_ERR_LIMIT, "parts: %d is outside 1..%lld (at most %d, and one %s per part)", parts,
                     (long long)(most_parts < FDEM_MAX_PARTS ? most_parts : FDEM_MAX_PARTS), FDEM_MAX_PARTS,
                     whole ? "block of " FDEM_STR(SUM_BLOCK) " tets" : "tet");
  if (m->n_tets > INT32_MAX / 4) /* the face graph's entries, 4 per tet, are 32-bit */
    return fdem_fail(err, FDEM_ERR_LIMIT, "the model's %lld tets are more than METIS's 32-bit indices hold",
                     (long long)m->n_tets);
  out->parts = parts, out->method = method, out->n_tets = m->n_tets, out->n_nodes = m->n_nodes;
  out->tet_part = malloc((size_t)(m->n_tets + 1) * sizeof *out->tet_part);
  out->node_part = malloc((size_t)(m->n_nodes + 1) * sizeof *out->node_part);
  out->tet_weight = malloc((size_t)(m->n_tets + 1) * sizeof *out->tet_weight);
  out->part = calloc((size_t)parts, sizeof *out->part);
  int32_t *crack_part = NULL;
  if (whole) crack_part = out->crack_part = malloc((size_t)(m->n_cracks + 1) * sizeof *crack_part);
  if (!out->tet_part || !out->node_part || !out->tet_weight || !out->part || (whole && !crack_part)) {
    fdem_partition_free(out);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the partition");
  }
  fdem_status st = tet_weights(m, adaptive, out->tet_weight, err);
  int empty = 0;
  if (st == FDEM_OK && method == FDEM_PARTITION_METIS_BLOCKS)
    st = cut_block_graph(m, parts, out->tet_weight, out->tet_part, &empty, err);
  if (st == FDEM_OK && whole) {
    if (method == FDEM_PARTITION_BLOCKS || empty) { /* METIS left a rank empty: the curve's cut, and said so */
      cut_blocks(m, parts, out->tet_weight, out->tet_part);
      out->method = FDEM_PARTITION_BLOCKS;
    }
    out->edge_cut = count_edge_cut(m, out->tet_part, err, &st);
    if (st == FDEM_OK) st = own_blocks(m, parts, out->tet_part, out->node_part, crack_part, err);
  } else if (st == FDEM_OK) {
    st = cut_tets(m, parts, out->tet_weight, out->tet_part, &out->edge_cut, err);
    if (st == FDEM_OK) st = own_nodes(m, out->tet_part, out->node_part, err);
  }
  if (st == FDEM_OK) {
    for (int64_t t = 0; t < m->n_tets; t++)
      out->part[out->tet_part[t]].owned_tets++, out->part[out->tet_part[t]].weight += out->tet_weight[t];
    for (int64_t n = 0; n < m->n_nodes; n++) out->part[out->node_part[n]].owned_nodes++;
    st = count_mesh_nodes(m, out, err);
  }
  if (st == FDEM_OK) st = count_ghosts(m, adaptive, out, crack_part ? out->tet_part : NULL, crack_part, err);
  if (st != FDEM_OK) {
    fdem_partition_free(out);
    return st;
  }
  double most = 0, sum = 0;
  for (int r = 0; r < parts; r++) {
    fdem_partition_part *q = &out->part[r];
    q->work_ns += NS_NODE * (double)(adaptive ? q->owned_mesh_nodes : q->owned_nodes);
    most = q->work_ns > most ? q->work_ns : most, sum += q->work_ns;
  }
  out->imbalance = sum > 0 ? most * parts / sum : 1.0;
  return FDEM_OK;
}

fdem_status fdem_partition_build(const fdem_model *m, int parts, int adaptive, fdem_partition *out, fdem_error *err)
{
  return fdem_partition_build_method(m, parts, adaptive, FDEM_PARTITION_METIS, out, err);
}

void fdem_partition_free(fdem_partition *p)
{
  free(p->tet_part), free(p->node_part), free(p->crack_part), free(p->tet_weight), free(p->part);
  memset(p, 0, sizeof *p);
}
