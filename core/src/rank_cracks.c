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
 * Contact and the fluid are replicated: every rank runs the whole contact
 * step and the whole fluid (wet set, volume, pressure, loads), which give
 * the same pairs, forces and pressure from the same state, and each node's
 * owner adds them in its gather. What they read beyond a rank's own nodes
 * and ghosts comes from the owners each step: the corners of every free
 * face's tet (contact), the nodes of every broken element (where the wet
 * set grows) and the fluid's surface. That costs every rank the whole
 * contact and fluid work and a message that grows with the free surface:
 * a dynamic halo would send only what lies near a rank's part (not built
 * yet). */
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
  p->shared_mark = calloc((size_t)s->n_nodes + 1, 1);
  p->shared_nodes = malloc((size_t)(s->n_nodes + 1) * sizeof *p->shared_nodes);
  p->shared_start = calloc((size_t)p->size + 1, sizeof *p->shared_start);
  p->shared_len = calloc((size_t)p->size, sizeof *p->shared_len);
  p->shared_count = calloc((size_t)p->size, sizeof *p->shared_count);
  p->shared_displ = calloc((size_t)p->size, sizeof *p->shared_displ);
  if (!p->cracks || !p->crack_block_own || !p->event_count || !p->event_displ || !p->event_buf || !p->shared_mark ||
      !p->shared_nodes || !p->shared_start || !p->shared_len || !p->shared_count || !p->shared_displ)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the rank's crack elements");
  for (int64_t n = 0; n < s->n_nodes; n++) p->shared_start[owner[n] + 1]++;
  for (int r = 0; r < p->size; r++) p->shared_start[r + 1] += p->shared_start[r];
  for (int64_t c = 0; c < nc; c++) {
    const int64_t *nd = &s->model->cracks[c].node[0][0];
    int local = p->cut.crack_part[c] == p->rank;
    for (int k = 0; k < 6; k++) local |= owner[nd[k]] == p->rank;
    if (local) p->cracks[p->n_cracks++] = c;
  }
  for (int64_t b = 0; b < ncb; b++) p->crack_block_own[b] = p->cut.crack_part[b * SUM_BLOCK] == p->rank;
  p->shared_events = p->shared_slots = -1; /* built at the first step */
  return FDEM_OK;
}

void rank_plan_cracks_free(rank_plan *p)
{
  free(p->cracks), free(p->crack_block_own), free(p->event_count), free(p->event_displ), free(p->event_buf);
  free(p->shared_mark), free(p->shared_nodes), free(p->shared_start), free(p->shared_len), free(p->shared_count);
  free(p->shared_displ);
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

static void share_copy(rank_plan *p, int64_t n)
{
  if (p->shared_mark[n]) return;
  int r = p->cut.node_part[n];
  p->shared_mark[n] = 1;
  p->shared_nodes[p->shared_start[r] + p->shared_len[r]++] = n;
}

/* Node n; with adaptive insertion every copy of its mesh node (which copy
 * leads a group, and so what a tet reads, changes as groups split). */
static void share_node(const fdem_sim *s, rank_plan *p, int64_t n)
{
  if (!p->mesh_start) {
    share_copy(p, n);
    return;
  }
  int64_t v = s->model->node_origin[n];
  for (int64_t j = p->mesh_start[v]; j < p->mesh_start[v + 1]; j++) share_copy(p, p->mesh_copy[j]);
}

/* A contact face slot's tet corners (its vertices among them). */
static void share_face(fdem_sim *s, rank_plan *p, int64_t f)
{
  const int32_t *tet = &s->tet_node[4 * s->contact.face_tet[f]];
  for (int k = 0; k < 4; k++) share_node(s, p, tet[k]);
}

/* A broken element: its 6 nodes and both faces' tets. */
static void share_broken(fdem_sim *s, rank_plan *p, int64_t c)
{
  const int64_t *nd = &s->model->cracks[c].node[0][0];
  for (int k = 0; k < 6; k++) share_node(s, p, nd[k]);
  if (s->contact.enabled) share_face(s, p, s->contact.n_boundary + 2 * c), share_face(s, p, s->contact.n_boundary + 2 * c + 1);
}

/* The set grows by what the events since the last call and the fluid's
 * new slots add: each a pure function of state every rank holds alike
 * (the events, the broken flags, the wet set), in the same order. */
static void shared_nodes_grow(fdem_sim *s, rank_plan *p)
{
  if (p->shared_events < 0) { /* the first step: what exists from the start */
    for (int64_t f = 0; s->contact.enabled && f < s->contact.n_boundary; f++) share_face(s, p, f);
    for (int64_t c = 0; c < s->n_cracks; c++)
      if (s->crack_state[c] == CRACK_BROKEN) share_broken(s, p, c); /* initial cracks, open joints */
    p->shared_events = 0;
  }
  for (int64_t e = p->shared_events; e < s->n_events; e++) share_broken(s, p, s->events[e].element);
  p->shared_events = s->n_events;
  for (int64_t i = p->shared_slots > 0 ? p->shared_slots : 0; i < s->fluid.n_slots; i++) /* slots only append */
    share_node(s, p, s->fluid.slot_node[i]);
  p->shared_slots = s->fluid.n_slots;
  for (int r = 0; r < p->size; r++) {
    p->shared_count[r] = (int)(6 * p->shared_len[r]);
    p->shared_displ[r] = r ? p->shared_displ[r - 1] + p->shared_count[r - 1] : 0;
  }
}

fdem_status rank_exchange_shared(fdem_sim *s, fdem_error *err)
{
  rank_plan *p = s->rank;
  if (!s->contact.enabled && !s->fluid.active) return FDEM_OK;
  if (p->shared_events != s->n_events || p->shared_slots != s->fluid.n_slots) shared_nodes_grow(s, p);
  double *f[6] = {s->x, s->y, s->z, s->vx, s->vy, s->vz};
  double *buf = p->share_buf; /* free between outputs; 9 doubles a node */
  for (int r = 0; r < p->size; r++) {
    const int64_t *nd = p->shared_nodes + p->shared_start[r], len = p->shared_len[r];
    double *d = buf + p->shared_displ[r];
    if (r == p->rank)
      for (int k = 0; k < 6; k++)
        for (int64_t i = 0; i < len; i++) d[k * len + i] = f[k][nd[i]];
  }
  fdem_status st = fdem_comm_allgather(buf, p->shared_count, p->shared_displ, err);
  if (st != FDEM_OK) return st;
  for (int r = 0; r < p->size; r++) {
    const int64_t *nd = p->shared_nodes + p->shared_start[r], len = p->shared_len[r];
    const double *d = buf + p->shared_displ[r];
    if (r != p->rank)
      for (int k = 0; k < 6; k++)
        for (int64_t i = 0; i < len; i++) f[k][nd[i]] = d[k * len + i];
  }
  return FDEM_OK;
}
