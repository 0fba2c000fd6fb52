/* Crack elements, their breaks and contact over MPI ranks (stage 2 of
 * docs/scaling.md, "How the MPI run is to step"); rank_plan.c has the rest.
 *
 * A crack element is computed on every rank it is local on: the rank of
 * its block, and the owners of its nodes (whose gather needs its forces).
 * Its force and its next state are a pure function of its nodes' positions
 * and velocities (ghosts there, exchanged every step) and its own state,
 * so every copy keeps the same bits. The rank of its block alone sums its
 * energies, records its break as a fracture event, and shares its state at
 * outputs.
 *
 * The events of a step reach every rank, merged in element order, which is
 * the order one process records them in (crack_collect_events): the list,
 * the broken counts and every element's broken flag are then the same
 * everywhere, and so is what reads them (contact's free set, the outputs).
 *
 * Contact is replicated: every rank runs the whole contact step, which
 * finds the same pairs and forces from the same state, and each node's
 * owner adds them in its gather. What it reads beyond a rank's own nodes
 * and ghosts (the corners of every free face's tet) comes from the owners
 * each step. That costs every rank the whole contact work and a message
 * that grows with the free surface: a dynamic halo would send only the
 * pairs near a rank's part (not built yet). */
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

#define EVENT_DOUBLES 18 /* time, step, element, centroid (3), area, mode, energy, face (9) */

fdem_status rank_plan_cracks(fdem_sim *s, rank_plan *p, fdem_error *err)
{
  const int64_t nc = s->n_cracks, ncb = (nc + SUM_BLOCK - 1) / SUM_BLOCK;
  const int32_t *owner = p->cut.node_part;
  p->cracks = malloc((size_t)(nc + 1) * sizeof *p->cracks);
  p->crack_block_own = calloc((size_t)ncb + 1, 1);
  p->event_count = calloc((size_t)p->size, sizeof *p->event_count);
  p->event_displ = calloc((size_t)p->size, sizeof *p->event_displ);
  p->event_buf = malloc((size_t)(EVENT_DOUBLES * nc + 1) * sizeof *p->event_buf);
  p->contact_mark = calloc((size_t)s->n_nodes + 1, 1);
  p->contact_nodes = malloc((size_t)(s->n_nodes + 1) * sizeof *p->contact_nodes);
  p->contact_count = calloc((size_t)p->size, sizeof *p->contact_count);
  p->contact_displ = calloc((size_t)p->size, sizeof *p->contact_displ);
  if (!p->cracks || !p->crack_block_own || !p->event_count || !p->event_displ || !p->event_buf || !p->contact_mark ||
      !p->contact_nodes || !p->contact_count || !p->contact_displ)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the rank's crack elements");
  for (int64_t c = 0; c < nc; c++) {
    const int64_t *nd = &s->model->cracks[c].node[0][0];
    int local = p->cut.crack_part[c] == p->rank;
    for (int k = 0; k < 6; k++) local |= owner[nd[k]] == p->rank;
    if (local) p->cracks[p->n_cracks++] = c;
  }
  for (int64_t b = 0; b < ncb; b++) p->crack_block_own[b] = p->cut.crack_part[b * SUM_BLOCK] == p->rank;
  p->contact_faces = -1; /* built at the first contact step */
  return FDEM_OK;
}

void rank_plan_cracks_free(rank_plan *p)
{
  free(p->cracks), free(p->crack_block_own), free(p->event_count), free(p->event_displ), free(p->event_buf);
  free(p->contact_mark), free(p->contact_nodes), free(p->contact_count), free(p->contact_displ);
}

int rank_owns_crack(const fdem_sim *s, int64_t c) { return !s->rank || s->rank->cut.crack_part[c] == s->rank->rank; }

static void pack_event(const fdem_fracture_event *e, double *d)
{
  d[0] = e->time, d[1] = (double)e->step, d[2] = (double)e->element;
  memcpy(&d[3], e->centroid, 3 * sizeof(double));
  d[6] = e->area, d[7] = (double)e->mode, d[8] = e->energy;
  memcpy(&d[9], e->face, 9 * sizeof(double));
}

static void unpack_event(const double *d, fdem_fracture_event *e)
{
  e->time = d[0], e->step = (int64_t)d[1], e->element = (int64_t)d[2];
  memcpy(e->centroid, &d[3], 3 * sizeof(double));
  e->area = d[6], e->mode = (fdem_fracture_mode)(int)d[7], e->energy = d[8];
  memcpy(e->face, &d[9], 9 * sizeof(double));
}

fdem_status rank_share_events(fdem_sim *s, int64_t first, fdem_error *err)
{
  rank_plan *p = s->rank;
  fdem_status st = fdem_comm_allgather_int((int)(EVENT_DOUBLES * (s->n_events - first)), p->event_count, err);
  if (st != FDEM_OK) return st;
  int total = 0;
  for (int r = 0; r < p->size; r++) p->event_displ[r] = total, total += p->event_count[r];
  if (total == 0) return FDEM_OK; /* most steps */
  double *mine = p->event_buf + p->event_displ[p->rank];
  for (int64_t i = first; i < s->n_events; i++) pack_event(&s->events[i], mine + EVENT_DOUBLES * (i - first));
  st = fdem_comm_allgather(p->event_buf, p->event_count, p->event_displ, err);
  if (st != FDEM_OK) return st;
  /* Each rank's events are in element order: merge them. */
  int64_t out = first;
  for (;;) {
    int best = -1;
    for (int r = 0; r < p->size; r++) {
      if (p->event_count[r] == 0) continue;
      if (best < 0 || p->event_buf[p->event_displ[r] + 2] < p->event_buf[p->event_displ[best] + 2]) best = r;
    }
    if (best < 0) break;
    fdem_fracture_event *e = &s->events[out++];
    unpack_event(p->event_buf + p->event_displ[best], e);
    p->event_displ[best] += EVENT_DOUBLES, p->event_count[best] -= EVENT_DOUBLES;
    s->crack_state[e->element] = CRACK_BROKEN;
    s->n_broken[e->mode]++;
  }
  s->n_events = out;
  return FDEM_OK;
}

/* The nodes contact reads: the corners of every free face's tet (its
 * vertices, the contactors, among them), sorted by owner then node so
 * that each owner's values are one segment of the exchange. Rebuilt when
 * the free set has changed (it only grows). */
static void contact_nodes_build(fdem_sim *s, rank_plan *p)
{
  const contact_state *c = &s->contact;
  const int32_t *owner = p->cut.node_part;
  for (int64_t i = 0; i < c->n_active; i++) {
    const int32_t *tet = &s->tet_node[4 * c->face_tet[c->active[i]]];
    for (int k = 0; k < 4; k++)
      if (!p->contact_mark[tet[k]]) p->contact_mark[tet[k]] = 1, p->contact_nodes[p->n_contact_nodes++] = tet[k];
  }
  /* Keys owner << 40 | node (halo.c's bound on the nodes), sorted, back to nodes. */
  for (int64_t i = 0; i < p->n_contact_nodes; i++)
    p->contact_nodes[i] |= (int64_t)owner[p->contact_nodes[i] & ((INT64_C(1) << 40) - 1)] << 40;
  sort_indices(p->contact_nodes, p->n_contact_nodes); /* no allocation (qsort may) */
  memset(p->contact_count, 0, (size_t)p->size * sizeof *p->contact_count);
  for (int64_t i = 0; i < p->n_contact_nodes; i++) {
    p->contact_count[p->contact_nodes[i] >> 40] += 6;
    p->contact_nodes[i] &= (INT64_C(1) << 40) - 1;
  }
  for (int r = 1; r < p->size; r++) p->contact_displ[r] = p->contact_displ[r - 1] + p->contact_count[r - 1];
  p->contact_faces = c->n_active;
}

fdem_status rank_exchange_contact(fdem_sim *s, fdem_error *err)
{
  rank_plan *p = s->rank;
  if (p->contact_faces != s->contact.n_active) contact_nodes_build(s, p);
  double *f[6] = {s->x, s->y, s->z, s->vx, s->vy, s->vz};
  double *buf = p->share_buf; /* free between outputs; 9 doubles a node */
  int64_t at = 0;
  for (int r = 0; r < p->size; r++) {
    int64_t n_r = p->contact_count[r] / 6;
    if (r == p->rank)
      for (int k = 0; k < 6; k++)
        for (int64_t i = 0; i < n_r; i++) buf[p->contact_displ[r] + k * n_r + i] = f[k][p->contact_nodes[at + i]];
    at += n_r;
  }
  fdem_status st = fdem_comm_allgather(buf, p->contact_count, p->contact_displ, err);
  if (st != FDEM_OK) return st;
  at = 0;
  for (int r = 0; r < p->size; r++) {
    int64_t n_r = p->contact_count[r] / 6;
    if (r != p->rank)
      for (int k = 0; k < 6; k++)
        for (int64_t i = 0; i < n_r; i++) f[k][p->contact_nodes[at + i]] = buf[p->contact_displ[r] + k * n_r + i];
    at += n_r;
  }
  return FDEM_OK;
}
