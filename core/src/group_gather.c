/* The node pass's view of adaptive insertion's groups (crack_insertion.c).
 *
 * A group of node copies tied by dormant faces moves as one node: its
 * force is the sum of its members' slots, its mass the sum of theirs. Read
 * member by member (each member's slot range, flags and mass) that costs a
 * cache miss per member and array, and the breakable region's node pass
 * ran slower than with every crack element present (4.3 against 2.8 ms a
 * step on the seed mesh). So each group keeps its tet corner slots in one
 * contiguous list, in member order, with its summed mass and its members'
 * masses by perm position: the node pass reads what the continuum's node
 * would. The sums are the member-by-member ones in the same order, so the
 * bits do not change.
 *
 * The lists live in glist in perm order, each group's region as long as
 * its members' slot ranges together: a split reorders members only within
 * the group's own range of perm, so its parts' regions tile the group's.
 * Only the tet corners are listed: a member that is a vertex of a live
 * element (its crack slots count), loaded, constrained, or on a boundary
 * face or named surface (the fluid, contact and loads read those) makes
 * the group "slow", taken member by member.
 */
#include <stdlib.h>

#include "sim_internal.h"

static void fill_group(fdem_sim *s, int32_t L)
{
  insertion_state *in = &s->ins;
  const int32_t *start = s->corner_start, *list = s->corner_list;
  const int32_t first = in->gstart[L], *member = &in->perm[first];
  const int64_t tet_slots = 4 * s->n_tets;
  int64_t at = in->goff[L];
  double M = 0;
  int slow = 0;
  for (int32_t i = 0; i < in->gcount[L]; i++) {
    int32_t m = member[i];
    for (int32_t e = start[m]; e < start[m + 1] && (list[e] >> 1) < tet_slots; e++) in->glist[at++] = list[e];
    M += s->mass_eff[m];
    in->pmeff[first + i] = s->mass_eff[m];
    slow |= s->is_loaded[m] | s->constrained[m] | in->has_live[m] | in->on_surface[m];
  }
  in->glen[L] = (int32_t)(at - in->goff[L]);
  in->gmass[L] = M;
  in->gslow[L] = slow != 0;
}

void groups_layout(fdem_sim *s, int32_t first_at, int32_t count, int64_t off)
{
  insertion_state *in = &s->ins;
  if (!in->lists_ready) return;
  for (int32_t i = first_at; i < first_at + count;) {
    int32_t L = in->perm[i];
    in->goff[L] = off;
    for (int32_t k = 0; k < in->gcount[L]; k++) {
      int32_t m = in->perm[i + k];
      off += s->corner_start[m + 1] - s->corner_start[m];
    }
    if (in->gcount[L] > 1) fill_group(s, L);
    i += in->gcount[L];
  }
}

void groups_refresh_masses(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  if (!in->lists_ready) return;
  for (int64_t L = 0; L < s->n_nodes; L++) {
    if (in->leader[L] != L || in->gcount[L] == 1) continue;
    const int32_t first = in->gstart[L], *member = &in->perm[first];
    double M = 0;
    for (int32_t i = 0; i < in->gcount[L]; i++) M += in->pmeff[first + i] = s->mass_eff[member[i]];
    in->gmass[L] = M;
  }
}

fdem_status groups_init(fdem_sim *s, fdem_error *err)
{
  insertion_state *in = &s->ins;
  if (!in->adaptive) return FDEM_OK;
  const int64_t nn = s->n_nodes, total = s->corner_start[nn];
  in->glist = malloc((size_t)(total > 0 ? total : 1) * sizeof(int32_t));
  in->glen = malloc((size_t)(nn > 0 ? nn : 1) * sizeof(int32_t));
  in->goff = malloc((size_t)(nn > 0 ? nn : 1) * sizeof(int64_t));
  in->gmass = malloc((size_t)(nn > 0 ? nn : 1) * sizeof(double));
  in->pmeff = malloc((size_t)(nn > 0 ? nn : 1) * sizeof(double));
  in->gslow = calloc((size_t)nn + 1, 1);
  in->on_surface = calloc((size_t)nn + 1, 1);
  if (!in->glist || !in->glen || !in->goff || !in->gmass || !in->pmeff || !in->gslow || !in->on_surface)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the node groups");
  /* What lies on a surface, the fluid's, contact's or a load's, may be read
   * before any load marks it (the cavity at zero pressure): stepped member
   * by member from the start. */
  const fdem_model *m = s->model;
  for (int64_t f = 0; f < m->n_boundary_faces; f++)
    for (int k = 0; k < 3; k++) in->on_surface[m->boundary[f].node[k]] = 1;
  for (int64_t f = 0; f < m->surface_offset[m->n_surfaces]; f++)
    for (int k = 0; k < 3; k++) in->on_surface[m->faces[f].node[k]] = 1;
  in->lists_ready = 1;
  groups_layout(s, 0, (int32_t)nn, 0);
  return FDEM_OK;
}

void groups_mark_slow(fdem_sim *s, int64_t n)
{
  insertion_state *in = &s->ins;
  if (!in->lists_ready) return;
  int32_t L = in->leader[n];
  if (in->gslow[L]) return;
  in->gslow[L] = 1;
  const int32_t *member = &in->perm[in->gstart[L]];
  for (int32_t i = 1; i < in->gcount[L]; i++) take_leader_state(s, member[i], L);
}

void groups_sync(fdem_sim *s)
{
  const insertion_state *in = &s->ins;
  if (!in->lists_ready) return;
  const int32_t *leader = in->leader;
#pragma omp parallel for schedule(static)
  for (int64_t n = 0; n < s->n_nodes; n++) {
    if (leader[n] != n) take_leader_state(s, n, leader[n]);
  }
}

void groups_free(fdem_sim *s)
{
  insertion_state *in = &s->ins;
  void *p[] = {in->glist, in->glen, in->goff, in->gmass, in->pmeff, in->gslow, in->on_surface};
  for (size_t i = 0; i < sizeof p / sizeof *p; i++) free(p[i]);
}
