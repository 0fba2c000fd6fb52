/* Adaptive crack insertion over MPI ranks (docs/scaling.md, "Running over
 * MPI ranks"); crack_insertion.c is the one-process mechanism.
 *
 * The groups (copies tied by dormant faces) are copies of one mesh node,
 * and with adaptive insertion every copy of a mesh node is in one node block
 * (topology.c's chunks), so one rank owns and steps each group whole.
 *
 * What the check reads is split by mesh node: a dormant face's mean traction
 * (its two tets' corner forces) is checked by the owner of its vertex 0,
 * which computes both tets (each has a copy of that vertex); the recovered
 * stress at vertex k by the owner of vertex k, which computes the tets of
 * that vertex's patch (those at the vertex, and beyond them where a patch
 * grew a ring: `extra` tets, computed there too and so in the halo). The
 * faces whose traction reached the threshold are gathered from every rank
 * each step, and every rank applies them in face order, exactly as one
 * process does: the dormant flags, the groups, each tet's leader, the live
 * list and the step's fall are the same on every rank. An element inserted
 * takes its offset from the owner of its vertex 0 (which has the traction
 * the face carries), and the energy it stores at insertion from the same
 * rank, so the energies booked are the same everywhere.
 *
 * A ghost then brings every copy of its mesh node (the halo's by_mesh_node):
 * a tet reads its group's leader, which changes as groups split. */
#include <stdlib.h>
#include <string.h>

#include "fdem/halo.h"
#include "sim_internal.h"

static int cmp_u64(const void *a, const void *b)
{
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return (x > y) - (x < y);
}

/* The owner of element c's vertex k (all its copies: one rank). */
static int32_t vertex_owner(const fdem_sim *s, const rank_plan *p, int64_t c, int k)
{
  return p->cut.node_part[s->model->cracks[c].node[0][k]];
}

/* Whether tet t is computed on rank r by the partition's rule alone. */
static int tet_local_on(const fdem_sim *s, const rank_plan *p, int64_t t, int32_t r)
{
  if (p->cut.tet_part[t] == r) return 1;
  for (int k = 0; k < 4; k++)
    if (p->cut.node_part[s->model->tet[4 * t + k]] == r) return 1;
  return 0;
}

fdem_status rank_plan_insertion(fdem_sim *s, rank_plan *p, fdem_halo_extra *extra, fdem_error *err)
{
  const insertion_state *in = &s->ins;
  const int64_t nt = s->n_tets, nc = s->n_cracks, nn = s->n_nodes, nv = in->n_rec_vertices;
  memset(extra, 0, sizeof *extra);
  extra->by_mesh_node = 1;
  p->check_mask = calloc((size_t)nc + 1, 1);
  p->rec_vertex_here = calloc((size_t)nv + 1, 1);
  p->rec_tet_here = calloc((size_t)in->n_rec_tets + 1, 1);
  p->crack_local = calloc((size_t)nc + 1, 1);
  p->active_local = malloc((size_t)(nc + 1) * sizeof *p->active_local);
  p->ins_count = calloc((size_t)p->size, sizeof *p->ins_count);
  p->ins_displ = calloc((size_t)p->size, sizeof *p->ins_displ);
  p->ins_at = calloc((size_t)p->size, sizeof *p->ins_at);
  p->ins_buf = malloc((size_t)(4 * nc + 1) * sizeof *p->ins_buf);
  p->extra_start = calloc((size_t)nt + 1, sizeof *p->extra_start);
  int64_t n_pairs = 0;
  for (int64_t v = 0; v < nv; v++) n_pairs += in->rec_start[v + 1] - in->rec_start[v];
  uint64_t *pair = malloc((size_t)(n_pairs + 1) * sizeof *pair);
  if (!p->check_mask || !p->rec_vertex_here || !p->rec_tet_here || !p->crack_local || !p->active_local ||
      !p->ins_count || !p->ins_displ || !p->ins_at || !p->ins_buf || !p->extra_start || !pair) {
    free(pair);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for adaptive insertion over ranks");
  }
  /* Each patch's tets to its vertex's owner, where the rule leaves them out. */
  n_pairs = 0;
  for (int64_t v = 0; v < nv; v++) {
    int32_t r = p->cut.node_part[in->rec_vertex_node[v]];
    for (int64_t j = in->rec_start[v]; j < in->rec_start[v + 1]; j++) {
      int64_t t = in->rec_tet[in->rec_entry_tet[j]];
      if (r == p->rank) p->rec_tet_here[in->rec_entry_tet[j]] = 1;
      if (!tet_local_on(s, p, t, r)) pair[n_pairs++] = (uint64_t)t << 16 | (uint64_t)r;
    }
    p->rec_vertex_here[v] = r == p->rank;
  }
  qsort(pair, (size_t)n_pairs, sizeof *pair, cmp_u64);
  int64_t u = 0;
  for (int64_t i = 0; i < n_pairs; i++)
    if (i == 0 || pair[i] != pair[i - 1]) pair[u++] = pair[i];
  p->extra_rank = malloc((size_t)(u + 1) * sizeof *p->extra_rank);
  if (!p->extra_rank) {
    free(pair);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for adaptive insertion over ranks");
  }
  for (int64_t i = 0; i < u; i++) {
    p->extra_rank[i] = (int32_t)(pair[i] & 0xffff);
    p->extra_start[(pair[i] >> 16) + 1]++;
  }
  for (int64_t t = 0; t < nt; t++) p->extra_start[t + 1] += p->extra_start[t];
  free(pair);
  extra->tet_start = p->extra_start, extra->tet_rank = p->extra_rank;
  for (int64_t c = 0; c < nc; c++) {
    uint8_t mask = vertex_owner(s, p, c, 0) == p->rank;
    for (int k = 0; k < 3; k++) mask |= (uint8_t)((vertex_owner(s, p, c, k) == p->rank) << (k + 1));
    p->check_mask[c] = mask;
  }
  /* Every copy of a mesh node, for the nodes contact and the fluid share. */
  int64_t n_mesh = in->n_mesh_nodes;
  p->mesh_start = calloc((size_t)n_mesh + 2, sizeof *p->mesh_start);
  p->mesh_copy = malloc((size_t)(nn + 1) * sizeof *p->mesh_copy);
  if (!p->mesh_start || !p->mesh_copy) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for adaptive insertion over ranks");
  for (int64_t n = 0; n < nn; n++) p->mesh_start[s->model->node_origin[n] + 2]++;
  for (int64_t k = 0; k < n_mesh; k++) p->mesh_start[k + 2] += p->mesh_start[k + 1];
  for (int64_t n = 0; n < nn; n++) p->mesh_copy[p->mesh_start[s->model->node_origin[n] + 1]++] = n;
  /* A group must be stepped where all its copies are owned: a model numbered
   * for initial insertion (fixed node blocks) run with adaptive insertion
   * could cut a mesh node's copies apart. */
  for (int64_t k = 0; k < n_mesh; k++)
    for (int64_t j = p->mesh_start[k] + 1; j < p->mesh_start[k + 1]; j++)
      if (p->cut.node_part[p->mesh_copy[j]] != p->cut.node_part[p->mesh_copy[p->mesh_start[k]]])
        return fdem_fail(err, FDEM_ERR_INTERNAL,
                         "adaptive insertion over ranks: mesh node %lld's copies are owned by ranks %d and %d (the model "
                         "was not numbered for adaptive insertion: build it from the scene it runs)",
                         (long long)k, p->cut.node_part[p->mesh_copy[p->mesh_start[k]]], p->cut.node_part[p->mesh_copy[j]]);
  p->active_version = -1;
  return FDEM_OK;
}

void rank_plan_insertion_free(rank_plan *p)
{
  void *a[] = {p->check_mask, p->rec_vertex_here, p->rec_tet_here, p->crack_local, p->active_local, p->ins_count,
               p->ins_displ, p->ins_at, p->ins_buf, p->extra_start, p->extra_rank, p->mesh_start, p->mesh_copy};
  for (size_t i = 0; i < sizeof a / sizeof *a; i++) free(a[i]);
}

const int64_t *rank_active_local(fdem_sim *s, int64_t *n)
{
  rank_plan *p = s->rank;
  const insertion_state *in = &s->ins;
  if (p->active_version != in->active_version) {
    p->n_active_local = 0;
    for (int64_t i = 0; i < in->n_active; i++)
      if (p->crack_local[in->active[i]]) p->active_local[p->n_active_local++] = in->active[i];
    p->active_version = in->active_version;
  }
  *n = p->n_active_local;
  return p->active_local;
}

/* The per-rank counts to displacements; the total. */
static int displace(rank_plan *p)
{
  int total = 0;
  for (int r = 0; r < p->size; r++) p->ins_displ[r] = total, p->ins_at[r] = total, total += p->ins_count[r];
  return total;
}

fdem_status rank_share_wants(fdem_sim *s, fdem_error *err)
{
  rank_plan *p = s->rank;
  insertion_state *in = &s->ins;
  const int64_t nc = s->n_cracks;
  int mine = 0;
  for (int64_t c = 0; c < nc; c++) {
    uint64_t word; /* eight flags at a time: almost all are 0 */
    if (c % 8 == 0 && c + 8 <= nc && (memcpy(&word, &in->want[c], 8), word == 0)) {
      c += 7;
      continue;
    }
    mine += in->want[c] != 0;
  }
  fdem_status st = fdem_comm_allgather_int(mine, p->ins_count, err);
  if (st != FDEM_OK) return st;
  if (displace(p) == 0) return FDEM_OK; /* most steps */
  double *out = p->ins_buf + p->ins_displ[p->rank];
  for (int64_t c = 0; c < nc && mine > 0; c++)
    if (in->want[c]) *out++ = (double)c, mine--;
  st = fdem_comm_allgather(p->ins_buf, p->ins_count, p->ins_displ, err);
  if (st != FDEM_OK) return st;
  for (int r = 0; r < p->size; r++)
    for (int i = 0; i < p->ins_count[r]; i++) in->want[(int64_t)p->ins_buf[p->ins_displ[r] + i]] = 1;
  return FDEM_OK;
}

/* Packs (out) or unpacks this step's new elements' values, `width` each,
 * every element's from the owner of its vertex 0, in new_list order. */
static fdem_status share_new(fdem_sim *s, int width, void (*pack)(fdem_sim *, int64_t, double *, int), fdem_error *err)
{
  rank_plan *p = s->rank;
  const insertion_state *in = &s->ins;
  for (int r = 0; r < p->size; r++) p->ins_count[r] = 0;
  for (int64_t i = 0; i < in->n_new; i++) p->ins_count[vertex_owner(s, p, in->new_list[i], 0)] += width;
  if (displace(p) == 0) return FDEM_OK;
  for (int64_t i = 0; i < in->n_new; i++)
    if (vertex_owner(s, p, in->new_list[i], 0) == p->rank) pack(s, i, p->ins_buf + p->ins_at[p->rank], 1), p->ins_at[p->rank] += width;
  fdem_status st = fdem_comm_allgather(p->ins_buf, p->ins_count, p->ins_displ, err);
  if (st != FDEM_OK) return st;
  for (int r = 0; r < p->size; r++) p->ins_at[r] = p->ins_displ[r];
  for (int64_t i = 0; i < in->n_new; i++) {
    int r = vertex_owner(s, p, in->new_list[i], 0);
    pack(s, i, p->ins_buf + p->ins_at[r], 0);
    p->ins_at[r] += width;
  }
  return FDEM_OK;
}

/* The offset and the late flag of the i-th new element. */
static void pack_offset(fdem_sim *s, int64_t i, double *d, int out)
{
  insertion_state *in = &s->ins;
  double *o = &in->offset[3 * in->new_list[i]];
  if (out) d[0] = o[0], d[1] = o[1], d[2] = o[2], d[3] = in->new_late[i];
  else o[0] = d[0], o[1] = d[1], o[2] = d[2], in->new_late[i] = (uint8_t)d[3];
}

/* The energy the i-th new element stores (into node_scratch[i]). */
static void pack_energy(fdem_sim *s, int64_t i, double *d, int out)
{
  if (out) d[0] = s->crack_energy[s->ins.new_list[i]];
  else s->node_scratch[i] = d[0];
}

fdem_status rank_share_offsets(fdem_sim *s, fdem_error *err) { return share_new(s, 4, pack_offset, err); }

fdem_status rank_share_new_energy(fdem_sim *s, fdem_error *err) { return share_new(s, 1, pack_energy, err); }
