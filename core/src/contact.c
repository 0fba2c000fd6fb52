/* Contact between free faces: pieces that broke off touch, slide and part.
 *
 * Free faces are the boundary faces of breakable tets and both faces of
 * every broken crack element; the set grows as the rock breaks (only what
 * the scene needs takes part). Contactors are the vertices of free faces.
 *
 * Broad phase (contact_search): a uniform hash grid of the free faces, each
 * face inflated by the search buffer b and filed in every cell its box
 * overlaps; each contactor node looks in its own cell only. Cost is linear
 * in the number of free faces. It is re-run when a contactor has moved more
 * than b/2 since the last search or when crack elements broke; the free set
 * then grows by the new faces only, and nothing in a step's search walks
 * the whole mesh.
 *
 * Narrow phase (contact_forces): node-to-face penalty. A node n at signed
 * distance d < 0 behind face f (outward normal N of the face's own tet),
 * projecting inside it (the face it is most inside of, when several), is
 * pushed out with F_n = k_n (-d), k_n = p_n A_n / h_f
 * (A_n: a third of the free-face area around the node, h_f: the altitude of
 * the face's tet), the reaction spread over f's vertices by the projection's
 * barycentric weights. Friction: an incremental tangential spring
 * k_t = p_t A_n / h_f on the relative slip, capped at tan(phi) F_n. Both
 * stiffnesses are capped so that contact never needs a smaller time step
 * (pair_stiffness: at most 0.25 m_i / dt^2 in all on any node i).
 * Excluded pairs: a node and a face of its own tet, and a node made from the
 * same mesh node as a vertex of the face (the two sides of one crack element
 * and their neighbours at a shared vertex: crack.c keeps their compression
 * penalty and friction while they stay aligned).
 *
 * Determinism: pairs are listed sorted by (node, face); each pair writes its
 * forces to its own 4 slots; a node sums its slots in pair order.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

#define BUFFER_FRACTION 0.3 /* search buffer, of the smallest free-face tet altitude */
#define DEPTH_FRACTION 0.3  /* deepest penetration taken as contact, of h_f */
#define EDGE_FADE 0.01 /* barycentric distance beyond a face's edge over which its force fades out */
#define ON_PLANE 1e-9   /* of h_f: a node this close to a face's plane is on it (round-off) */
/* A face presses on a node only if its outward normal and the node's own
 * (the area-weighted normal of its free faces) point against each other:
 * n_f . n_node < -FACING (cos 78 degrees). A cube's corner meets a face at
 * -0.58, an edge at -0.71; a node of a slab lying under a block's side face
 * is at 0 and is not pushed out sideways through it (without this rule such
 * a node, on the block's bottom plane just inside its footprint, took a
 * force of k_n times its distance to the side face: a snag at every edge). */
#define FACING 0.2
#define CAP 0.25           /* of m / dt^2: the most stiffness contact may add to a node */
#define DASHPOT_CAP 0.5    /* of m / dt: the most damping contact may add to a node (half of it per side) */

static int64_t cell_key(const contact_state *c, double x, double y, double z)
{
  int64_t ix = (int64_t)floor(x * c->inv_cell), iy = (int64_t)floor(y * c->inv_cell), iz = (int64_t)floor(z * c->inv_cell);
  uint64_t h = (uint64_t)ix * 73856093u ^ (uint64_t)iy * 19349663u ^ (uint64_t)iz * 83492791u;
  return (int64_t)(h & (uint64_t)(c->n_buckets - 1));
}

/* Which boundary faces are contact faces: those of breakable tets, and those
 * the scene's contact region names (every outer face, the outer faces of
 * named volumes, or named surfaces). One flag per boundary face in *out. */
/* Friction angle of the material of tet t (per named volume, else the default). */
static double tet_friction_deg(const fdem_sim *s, int64_t t)
{
  int v = s->model->tet_volume[t];
  const char *name = v >= 0 && v < s->model->n_volumes ? s->model->volume_names[v] : NULL;
  return fdem_scene_material_for(s->scene, name)->friction_angle_deg;
}

static fdem_status contact_faces_of_scene(const fdem_sim *s, uint8_t **out, fdem_error *err)
{
  const fdem_model *m = s->model;
  const fdem_contact_region *cr = &s->scene->contact;
  uint8_t *flag = calloc((size_t)m->n_boundary_faces + 1, 1), *chosen = NULL;
  if (!flag) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  if (cr->type == FDEM_CONTACT_VOLUMES) {
    chosen = calloc((size_t)m->n_volumes + 1, 1);
    for (int i = 0; chosen && i < cr->count; i++) {
      int v = -1;
      for (int k = 0; k < m->n_volumes; k++)
        if (!strcmp(m->volume_names[k], cr->names[i])) v = k;
      if (v < 0) {
        free(flag);
        free(chosen);
        return fdem_fail(err, FDEM_ERR_INVALID_SCENE, "/contact/volumes/%d: no volume named \"%s\"", i, cr->names[i]);
      }
      chosen[v] = 1;
    }
  } else if (cr->type == FDEM_CONTACT_SURFACES) {
    chosen = calloc((size_t)m->n_tets * 4 + 1, 1); /* per tet face: 1 outer face, 2 also on a named surface */
    for (int64_t i = 0; chosen && i < m->n_boundary_faces; i++) chosen[4 * m->boundary[i].tet + m->boundary[i].local] = 1;
    for (int i = 0; chosen && i < cr->count; i++) {
      int sid = fdem_model_find_surface(m, cr->names[i]);
      int64_t outer = 0;
      for (int64_t k = sid < 0 ? 0 : m->surface_offset[sid]; sid >= 0 && k < m->surface_offset[sid + 1]; k++) {
        uint8_t *f = &chosen[4 * m->faces[k].tet + m->faces[k].local];
        if (*f) *f = 2, outer++;
      }
      if (sid < 0 || outer == 0) {
        free(flag);
        free(chosen);
        return fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                         sid < 0 ? "/contact/surfaces/%d: no surface named \"%s\""
                                 : "/contact/surfaces/%d: surface \"%s\" has no outer faces (contact acts on a body's outside; "
                                   "an inner surface is glued unless it is breakable or a joint)",
                         i, cr->names[i]);
      }
    }
  }
  if (cr->type >= FDEM_CONTACT_VOLUMES && !chosen) {
    free(flag);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  }
  for (int64_t i = 0; i < m->n_boundary_faces; i++) {
    const fdem_face *b = &m->boundary[i];
    int vol = m->tet_volume[b->tet];
    flag[i] = m->tet_breakable[b->tet] || cr->type == FDEM_CONTACT_ALL ||
              (cr->type == FDEM_CONTACT_VOLUMES && vol >= 0 && chosen[vol]) ||
              (cr->type == FDEM_CONTACT_SURFACES && chosen[4 * b->tet + b->local] == 2);
  }
  free(chosen);
  *out = flag;
  return FDEM_OK;
}

fdem_status contact_init(fdem_sim *s, fdem_error *err)
{
  contact_state *c = &s->contact;
  const fdem_model *m = s->model;
  memset(c, 0, sizeof *c);
  uint8_t *takes_part = NULL; /* per boundary face: a contact face */
  fdem_status st = contact_faces_of_scene(s, &takes_part, err);
  if (st != FDEM_OK) return st;
  int64_t nb = 0;
  for (int64_t i = 0; i < m->n_boundary_faces; i++) nb += takes_part[i];
  if (nb == 0 && s->n_cracks == 0) { /* nothing can break or touch: no contact at all */
    free(takes_part);
    return FDEM_OK;
  }
  /* Face slots: the boundary faces that take part, then 2 per crack element. */
  c->n_faces = nb + 2 * s->n_cracks;
  c->n_boundary = nb;
  c->face_node = malloc((size_t)c->n_faces * 3 * sizeof(int64_t));
  c->face_tet = malloc((size_t)c->n_faces * sizeof(int64_t));
  c->face_h = malloc((size_t)c->n_faces * sizeof(double));
  c->face_mu = malloc((size_t)c->n_faces * sizeof(double));
  c->node_mu = malloc((size_t)s->n_nodes * sizeof(double));
  c->active = malloc((size_t)c->n_faces * sizeof(int64_t));
  c->node_area = calloc((size_t)s->n_nodes, sizeof(double));
  c->is_contactor = calloc((size_t)s->n_nodes, 1);
  c->contactors = malloc((size_t)s->n_nodes * sizeof(int64_t));
  c->ref = malloc((size_t)s->n_nodes * 3 * sizeof(double));
  c->node_row = malloc((size_t)s->n_nodes * sizeof(int32_t));
  c->face_free = calloc((size_t)c->n_faces, 1);
  c->node_ft = calloc((size_t)s->n_nodes * 3, sizeof(double));
  c->node_face = malloc((size_t)s->n_nodes * sizeof(int64_t));
  c->node_normal = calloc((size_t)s->n_nodes * 3, sizeof(double));
  if (c->node_face && c->node_row)
    for (int64_t n = 0; n < s->n_nodes; n++) c->node_face[n] = -1, c->node_row[n] = -1;
  if (!c->face_node || !c->face_tet || !c->face_h || !c->face_mu || !c->node_mu || !c->active || !c->node_area || !c->is_contactor ||
      !c->contactors || !c->ref || !c->node_row || !c->face_free || !c->node_ft || !c->node_face || !c->node_normal) {
    free(takes_part);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld contact faces", (long long)c->n_faces);
  }
  int64_t f = 0;
  for (int64_t i = 0; i < m->n_boundary_faces; i++) {
    if (!takes_part[i]) continue;
    memcpy(&c->face_node[3 * f], m->boundary[i].node, 3 * sizeof(int64_t));
    c->face_tet[f] = m->boundary[i].tet;
    c->face_mu[f++] = tan(tet_friction_deg(s, m->boundary[i].tet) * M_PI / 180);
  }
  for (int64_t k = 0; k < s->n_cracks; k++)
    for (int side = 0; side < 2; side++, f++) {
      const fdem_crack_element *ce = &m->cracks[k];
      /* Side 0's vertices are listed with the normal pointing away from
       * tet[0]: its outward order. Side 1 faces the other way. */
      int64_t *nd = &c->face_node[3 * f];
      nd[0] = ce->node[side][0];
      nd[1] = ce->node[side][side ? 2 : 1];
      nd[2] = ce->node[side][side ? 1 : 2];
      c->face_tet[f] = ce->tet[side];
      c->face_mu[f] = s->crack_par[k].tan_phi; /* a joint's own friction once it has parted */
    }
  free(takes_part);
  double hmin = INFINITY;
  for (f = 0; f < c->n_faces; f++) {
    const int64_t *tet = &m->tet[4 * c->face_tet[f]], *nd = &c->face_node[3 * f];
    int64_t apex = -1;
    for (int k = 0; k < 4; k++)
      if (tet[k] != nd[0] && tet[k] != nd[1] && tet[k] != nd[2]) apex = tet[k];
    double a[3];
    face_area(m->x0, m->y0, m->z0, nd, a);
    double an = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    double h = fabs((m->x0[apex] - m->x0[nd[0]]) * a[0] + (m->y0[apex] - m->y0[nd[0]]) * a[1] +
                    (m->z0[apex] - m->z0[nd[0]]) * a[2]) / an;
    c->face_h[f] = h;
    hmin = fmin(hmin, h);
  }
  c->buffer = BUFFER_FRACTION * hmin;
  const fdem_material *mat = &s->scene->material;
  c->p_n = mat->normal_contact_penalty;
  c->capped_min_fraction = 1;
  c->p_t = mat->tangential_contact_penalty;
  c->damping_ratio = mat->contact_damping_ratio;
  c->need_search = 1;
  c->enabled = 1;
  return FDEM_OK;
}

void contact_free(fdem_sim *s)
{
  contact_state *c = &s->contact;
  void *p[] = {c->face_node, c->face_tet, c->face_h, c->face_mu, c->node_mu, c->active, c->node_area, c->is_contactor, c->contactors,
               c->ref, c->node_row, c->face_free, c->row_nodes, c->row_start, c->gather_list, c->pair_node, c->pair_face, c->pair_k, c->node_ft, c->node_face, c->node_normal,
               c->pair_force, c->pair_prev, c->old_node, c->old_face, c->run_start, c->old_prev, c->bucket_start,
               c->bucket_faces, c->face_box, c->entry_key, c->entry_face, c->pair_scratch, c->pair_blocks};
  for (size_t i = 0; i < sizeof p / sizeof *p; i++) free(p[i]);
  memset(c, 0, sizeof *c);
}

/* Grows an array to hold n items of `size` bytes (outside the step's
 * steady state: only when the contact set outgrows every size seen). */
static int reserve(void **p, int64_t *cap, int64_t n, size_t size)
{
  if (n <= *cap) return 0;
  int64_t want = *cap ? *cap : 1024;
  while (want < n) want *= 2;
  void *q = realloc(*p, (size_t)want * size);
  if (!q) return -1;
  *p = q;
  *cap = want;
  return 0;
}

/* Puts free face f in the set: its vertices' tributary areas grow, and a
 * vertex seen for the first time becomes a contactor. */
static void add_free_face(contact_state *c, const fdem_model *m, int64_t f)
{
  if (c->face_free[f]) return;
  c->face_free[f] = 1;
  c->active[c->n_active++] = f;
  double a[3]; /* reference areas: the same on a resumed run as on the first */
  face_area(m->x0, m->y0, m->z0, &c->face_node[3 * f], a);
  double third = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) / 3;
  for (int k = 0; k < 3; k++) {
    int64_t n = c->face_node[3 * f + k];
    c->node_area[n] += third;
    if (!c->is_contactor[n]) {
      c->is_contactor[n] = 1;
      c->contactors[c->n_contactors++] = n;
      c->node_mu[n] = c->face_mu[f];
    }
    c->node_mu[n] = fmin(c->node_mu[n], c->face_mu[f]);
  }
}

/* The two faces of broken crack element k. */
static void add_broken(contact_state *c, const fdem_model *m, int64_t k)
{
  add_free_face(c, m, c->n_boundary + 2 * k);
  add_free_face(c, m, c->n_boundary + 2 * k + 1);
}

/* Free faces, their contactor vertices and tributary areas, from scratch:
 * the boundary faces, then the broken elements in the order they broke,
 * which is the order the step adds them in (contact_step), so that the
 * areas' sums have the same bits on a resumed run. Initial cracks come
 * before the events, elements broken without an event (set by a benchmark)
 * last, both in index order. */
static void collect_active(fdem_sim *s)
{
  contact_state *c = &s->contact;
  const fdem_model *m = s->model;
  for (int64_t i = 0; i < c->n_contactors; i++) {
    c->is_contactor[c->contactors[i]] = 0;
    c->node_area[c->contactors[i]] = 0;
  }
  for (int64_t i = 0; i < c->n_active; i++) c->face_free[c->active[i]] = 0;
  c->n_active = 0;
  c->n_contactors = 0;
  for (int64_t f = 0; f < c->n_boundary; f++) add_free_face(c, m, f);
  for (int64_t k = 0; k < s->n_cracks; k++) /* initial cracks: broken from the start */
    if (m->cracks[k].open) add_broken(c, m, k);
  for (int64_t e = 0; e < s->n_events; e++) add_broken(c, m, s->events[e].element);
  for (int64_t k = 0; k < s->n_cracks; k++)
    if (s->crack_state[k] == CRACK_BROKEN) add_broken(c, m, k);
  c->events_seen = s->n_events;
  sort_indices(c->active, c->n_active);
  sort_indices(c->contactors, c->n_contactors);
}

/* The faces of the elements that broke since the last call. */
static void add_new_breaks(fdem_sim *s)
{
  contact_state *c = &s->contact;
  if (s->n_events <= c->events_seen) return;
  for (int64_t e = c->events_seen; e < s->n_events; e++) add_broken(c, s->model, s->events[e].element);
  c->events_seen = s->n_events;
  sort_indices(c->active, c->n_active);
  sort_indices(c->contactors, c->n_contactors);
}

/* Files the active faces in the hash grid (counting sort by bucket: faces in
 * a bucket stay in face order). Cells are about the mean edge (plus the
 * buffer): a face goes into every cell its inflated box overlaps, a node
 * looks in its own cell only. Cells no smaller than a quarter of the longest
 * edge keep a face within 5 cells per axis. */
#define MAX_FACE_CELLS 125
static int build_grid(fdem_sim *s)
{
  contact_state *c = &s->contact;
  double emax = 0, esum = 0;
  for (int64_t i = 0; i < c->n_active; i++) {
    const int64_t *nd = &c->face_node[3 * c->active[i]];
    for (int k = 0; k < 3; k++) {
      int64_t a = nd[k], b = nd[(k + 1) % 3];
      double dx = s->x[a] - s->x[b], dy = s->y[a] - s->y[b], dz = s->z[a] - s->z[b], e = sqrt(dx * dx + dy * dy + dz * dz);
      emax = fmax(emax, e);
      esum += e;
    }
  }
  double emean = c->n_active ? esum / (3.0 * (double)c->n_active) : 0;
  double cell = fmax(fmax(emean, 0.25 * emax) + 2 * c->buffer, 1e-12);
  c->inv_cell = 1.0 / cell;
  int64_t nb = 1;
  while (nb < 2 * c->n_active) nb *= 2;
  c->n_buckets = nb;
  if (reserve((void **)&c->bucket_start, &c->cap_buckets, nb + 1, sizeof(int64_t)) ||
      reserve((void **)&c->face_box, &c->cap_boxes, 6 * c->n_active, sizeof(double)))
    return -1;
  int64_t ne = 0;
  for (int64_t i = 0; i < c->n_active; i++) {
    const int64_t *nd = &c->face_node[3 * c->active[i]];
    double *box = &c->face_box[6 * i];
    for (int d = 0; d < 3; d++) box[d] = INFINITY, box[3 + d] = -INFINITY;
    for (int k = 0; k < 3; k++) {
      double p[3] = {s->x[nd[k]], s->y[nd[k]], s->z[nd[k]]};
      for (int d = 0; d < 3; d++) box[d] = fmin(box[d], p[d]), box[3 + d] = fmax(box[3 + d], p[d]);
    }
    for (int d = 0; d < 3; d++) box[d] -= c->buffer, box[3 + d] += c->buffer;
    /* Every cell the box overlaps; duplicate keys (hash collisions) dropped. */
    int64_t lo[3], hi[3], keys[MAX_FACE_CELLS];
    int nk = 0;
    for (int d = 0; d < 3; d++) lo[d] = (int64_t)floor(box[d] * c->inv_cell), hi[d] = (int64_t)floor(box[3 + d] * c->inv_cell);
    for (int64_t ix = lo[0]; ix <= hi[0]; ix++)
      for (int64_t iy = lo[1]; iy <= hi[1]; iy++)
        for (int64_t iz = lo[2]; iz <= hi[2] && nk < MAX_FACE_CELLS; iz++) {
          int64_t key = cell_key(c, ((double)ix + 0.5) * cell, ((double)iy + 0.5) * cell, ((double)iz + 0.5) * cell);
          int dup = 0;
          for (int j = 0; j < nk; j++) dup |= keys[j] == key;
          if (!dup) keys[nk++] = key;
        }
    if (reserve((void **)&c->entry_key, &c->cap_entries, ne + nk, sizeof(int64_t)) ||
        reserve((void **)&c->entry_face, &c->cap_entry_faces, c->cap_entries, sizeof(int64_t)))
      return -1;
    for (int j = 0; j < nk; j++) {
      c->entry_key[ne] = keys[j];
      c->entry_face[ne++] = i;
    }
  }
  if (reserve((void **)&c->bucket_faces, &c->cap_bucket_faces, ne > 0 ? ne : 1, sizeof(int64_t))) return -1;
  memset(c->bucket_start, 0, (size_t)(nb + 1) * sizeof(int64_t));
  for (int64_t e = 0; e < ne; e++) c->bucket_start[c->entry_key[e] + 1]++;
  for (int64_t b = 0; b < nb; b++) c->bucket_start[b + 1] += c->bucket_start[b];
  for (int64_t e = 0; e < ne; e++) c->bucket_faces[c->bucket_start[c->entry_key[e]]++] = c->entry_face[e];
  for (int64_t b = nb; b > 0; b--) c->bucket_start[b] = c->bucket_start[b - 1];
  c->bucket_start[0] = 0;
  return 0;
}

/* A node never touches a face of its own tet, nor a face with a vertex made
 * from its own mesh node. */
static int excluded(const fdem_sim *s, int64_t n, int64_t f)
{
  const contact_state *c = &s->contact;
  const int64_t *tet = &s->model->tet[4 * c->face_tet[f]], *nd = &c->face_node[3 * f];
  const int64_t *origin = s->model->node_origin;
  for (int k = 0; k < 4; k++)
    if (tet[k] == n) return 1;
  for (int k = 0; k < 3; k++)
    if (origin[nd[k]] == origin[n]) return 1;
  return 0;
}

static int inside_box(const double *box, double x, double y, double z)
{
  return x >= box[0] && x <= box[3] && y >= box[1] && y <= box[4] && z >= box[2] && z <= box[5];
}

static int reserve_pairs(contact_state *c, int64_t n)
{
  if (reserve((void **)&c->pair_node, &c->cap_pairs, n, sizeof(int64_t))) return -1;
  int64_t cap = c->cap_pairs;
  return reserve((void **)&c->pair_face, &c->cap_pair_face, cap, sizeof(int64_t)) ||
         reserve((void **)&c->pair_k, &c->cap_pair_k, 2 * cap, sizeof(double)) ||
         reserve((void **)&c->pair_force, &c->cap_pair_force, 12 * cap, sizeof(double)) ||
         reserve((void **)&c->pair_prev, &c->cap_pair_prev, 12 * cap, sizeof(double)) ||
         reserve((void **)&c->pair_scratch, &c->cap_pair_scratch, cap, sizeof(double)) ||
         reserve((void **)&c->pair_blocks, &c->cap_pair_blocks, cap / SUM_BLOCK + 2, sizeof(double));
}

/* Candidate pairs, sorted by (node, face); friction state carried over from
 * the previous list by a merge of the two sorted lists. */
static int find_pairs(fdem_sim *s)
{
  contact_state *c = &s->contact;
  /* Keep the old list for the merge. */
  int64_t n_old = c->n_pairs;
  if (reserve((void **)&c->old_node, &c->cap_old, n_old + 1, sizeof(int64_t))) return -1;
  int64_t cap_old = c->cap_old;
  if (reserve((void **)&c->old_face, &c->cap_old_face, cap_old, sizeof(int64_t)) ||
      reserve((void **)&c->old_prev, &c->cap_old_prev, 12 * cap_old, sizeof(double)))
    return -1;
  if (n_old > 0) {
    memcpy(c->old_node, c->pair_node, (size_t)n_old * sizeof(int64_t));
    memcpy(c->old_face, c->pair_face, (size_t)n_old * sizeof(int64_t));
    memcpy(c->old_prev, c->pair_prev, (size_t)n_old * 12 * sizeof(double));
  }
  /* Contactors in node order: the list comes out sorted. */
  int64_t np = 0;
  for (int64_t ci = 0; ci < c->n_contactors; ci++) {
    int64_t n = c->contactors[ci];
    int64_t key = cell_key(c, s->x[n], s->y[n], s->z[n]);
    for (int64_t e = c->bucket_start[key]; e < c->bucket_start[key + 1]; e++) {
      int64_t i = c->bucket_faces[e], f = c->active[i];
      if (!inside_box(&c->face_box[6 * i], s->x[n], s->y[n], s->z[n]) || excluded(s, n, f)) continue;
      if (reserve_pairs(c, np + 1)) return -1;
      c->pair_node[np] = n;
      c->pair_face[np++] = f;
    }
  }
  /* Faces within a bucket are in active order = face order: sorted. */
  c->n_pairs = np;
  int64_t j = 0;
  for (int64_t p = 0; p < np; p++) {
    while (j < n_old && (c->old_node[j] < c->pair_node[p] ||
                         (c->old_node[j] == c->pair_node[p] && c->old_face[j] < c->pair_face[p])))
      j++;
    int same = j < n_old && c->old_node[j] == c->pair_node[p] && c->old_face[j] == c->pair_face[p];
    for (int d = 0; d < 12; d++) c->pair_prev[12 * p + d] = same ? c->old_prev[12 * j + d] : 0;
  }
  return 0;
}

/* Runs of pairs that share a node (the list is sorted by node). */
static int build_runs(contact_state *c)
{
  if (reserve((void **)&c->run_start, &c->cap_runs, c->n_pairs + 1, sizeof(int64_t))) return -1;
  c->n_runs = 0;
  for (int64_t p = 0; p < c->n_pairs; p++)
    if (p == 0 || c->pair_node[p] != c->pair_node[p - 1]) c->run_start[c->n_runs++] = p;
  c->run_start[c->n_runs] = c->n_pairs;
  return 0;
}

/* Penalties of each pair, capped for stability at the current step: the
 * springs on any node i may add up to at most 0.25 m_i / dt^2 (Gershgorin:
 * the contact part of the node's frequency then stays below 0.71 / dt, and
 * the element and crack penalties keep the rest of the margin), shared
 * evenly among the candidate pairs the node takes part in (as contactor or
 * face vertex). Needs the gather lists (build_gather). */
static void pair_stiffness(fdem_sim *s)
{
  contact_state *c = &s->contact;
  const int64_t *start = c->row_start;
  double inv_dt2 = 1.0 / (s->dt * s->dt);
  for (int64_t p = 0; p < c->n_pairs; p++) {
    int64_t n = c->pair_node[p], f = c->pair_face[p];
    const int64_t *nd = &c->face_node[3 * f];
    int64_t who[4] = {n, nd[0], nd[1], nd[2]};
    double cap = INFINITY;
    for (int k = 0; k < 4; k++) {
      int64_t r = c->node_row[who[k]], cnt = start[r + 1] - start[r];
      cap = fmin(cap, CAP * s->mass[who[k]] / (double)(cnt > 0 ? cnt : 1) * inv_dt2);
    }
    double scale = c->node_area[n] / c->face_h[f];
    c->pair_k[2 * p] = fmin(c->p_n * scale, cap);
    c->pair_k[2 * p + 1] = fmin(c->p_t * scale, cap);
    /* A lowered penalty is the user's to know: softer contact, more overlap. */
    double want = fmax(c->p_n, c->p_t) * scale;
    if (want > cap) {
      c->capped_pairs++;
      c->capped_min_fraction = fmin(c->capped_min_fraction, cap / want);
    }
  }
}

/* Gather lists: the nodes with contact slots (rows) and
 * each one's slots in increasing order; slot 4p is pair p's node, 4p + 1 + k
 * face vertex k. Costs the pairs' size, not the mesh's. */
static int build_gather(fdem_sim *s)
{
  contact_state *c = &s->contact;
  int64_t ns = 4 * c->n_pairs;
  for (int64_t r = 0; r < c->n_rows; r++) c->node_row[c->row_nodes[r]] = -1;
  if (reserve((void **)&c->gather_list, &c->cap_gather, ns > 0 ? ns : 1, sizeof(int64_t)) ||
      reserve((void **)&c->row_nodes, &c->cap_rows, ns > 0 ? ns : 1, sizeof(int64_t)) ||
      reserve((void **)&c->row_start, &c->cap_row_start, ns + 1, sizeof(int64_t)))
    return -1;
  /* Rows in order of first appearance: where a node's list lives does not
   * matter, only the order inside it (increasing slots, from the fill). */
  int64_t *rows = c->row_nodes, u = 0;
  for (int64_t p = 0; p < c->n_pairs; p++)
    for (int k = -1; k < 3; k++) {
      int64_t n = k < 0 ? c->pair_node[p] : c->face_node[3 * c->pair_face[p] + k];
      if (c->node_row[n] < 0) c->node_row[n] = (int32_t)u, rows[u++] = n;
    }
  c->n_rows = u;
  int64_t *start = c->row_start;
  memset(start, 0, (size_t)(u + 1) * sizeof(int64_t));
  for (int64_t p = 0; p < c->n_pairs; p++) {
    start[c->node_row[c->pair_node[p]] + 1]++;
    for (int k = 0; k < 3; k++) start[c->node_row[c->face_node[3 * c->pair_face[p] + k]] + 1]++;
  }
  for (int64_t r = 0; r < u; r++) start[r + 1] += start[r];
  for (int64_t p = 0; p < c->n_pairs; p++) {
    c->gather_list[start[c->node_row[c->pair_node[p]]]++] = 4 * p;
    for (int k = 0; k < 3; k++) c->gather_list[start[c->node_row[c->face_node[3 * c->pair_face[p] + k]]]++] = 4 * p + 1 + k;
  }
  for (int64_t r = u; r > 0; r--) start[r] = start[r - 1];
  start[0] = 0;
  return 0;
}

/* Each contactor's own outward normal: the sum of its free faces' area
 * vectors at the positions of the last search (ref), unit length. Faces in
 * active order, one thread: the same bits on a resumed run. */
static void node_normals(fdem_sim *s)
{
  contact_state *c = &s->contact;
  for (int64_t i = 0; i < c->n_contactors; i++) {
    double *v = &c->node_normal[3 * c->contactors[i]];
    v[0] = v[1] = v[2] = 0;
  }
  for (int64_t i = 0; i < c->n_active; i++) {
    const int64_t *nd = &c->face_node[3 * c->active[i]];
    const double *a = &c->ref[3 * nd[0]], *b = &c->ref[3 * nd[1]], *q = &c->ref[3 * nd[2]];
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {q[0] - a[0], q[1] - a[1], q[2] - a[2]};
    double N[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (int k = 0; k < 3; k++)
      for (int dim = 0; dim < 3; dim++) c->node_normal[3 * nd[k] + dim] += N[dim];
  }
  /* Where the faces around a node cancel (the rim of a disc crack in
   * unbroken rock, both sides on merged nodes) the node has no side: its
   * normal is left zero and the facing test is skipped for it. */
  for (int64_t i = 0; i < c->n_contactors; i++) {
    int64_t n = c->contactors[i];
    double *v = &c->node_normal[3 * n], len = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    int has_side = len > 1e-6 * 3 * c->node_area[n]; /* node_area is a third of the faces' area */
    for (int dim = 0; dim < 3; dim++) v[dim] = has_side ? v[dim] / len : 0;
  }
}

/* Grid, pairs and gather lists of the current free set. */
static fdem_status search_active(fdem_sim *s, fdem_error *err)
{
  contact_state *c = &s->contact;
  if (build_grid(s) || find_pairs(s) || build_runs(c) || build_gather(s))
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld contact pairs", (long long)c->n_pairs);
  pair_stiffness(s);
  for (int64_t i = 0; i < c->n_contactors; i++) {
    int64_t n = c->contactors[i];
    c->ref[3 * n] = s->x[n], c->ref[3 * n + 1] = s->y[n], c->ref[3 * n + 2] = s->z[n];
  }
  node_normals(s);
  c->need_search = 0;
  c->searches++;
  return FDEM_OK;
}

fdem_status contact_search(fdem_sim *s, fdem_error *err)
{
  collect_active(s);
  return search_active(s, err);
}

fdem_status contact_reserve_pairs(fdem_sim *s, int64_t n, fdem_error *err)
{
  contact_state *c = &s->contact;
  if (reserve_pairs(c, n > 0 ? n : 1))
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld contact pairs", (long long)n);
  c->n_pairs = n;
  return FDEM_OK;
}

void contact_rebuild(fdem_sim *s)
{
  collect_active(s);
  node_normals(s);
  if (build_runs(&s->contact) == 0 && build_gather(s) == 0) pair_stiffness(s);
  else s->contact.need_search = 1;
}

/* Nonzero when some contactor moved more than half the buffer since the
 * last search (a max over nodes: the same answer on any thread count). */
static int moved_too_far(const fdem_sim *s)
{
  const contact_state *c = &s->contact;
  double lim2 = 0.25 * c->buffer * c->buffer;
  int far = 0;
#pragma omp parallel for reduction(| : far) schedule(static)
  for (int64_t i = 0; i < c->n_contactors; i++) {
    int64_t n = c->contactors[i];
    double dx = s->x[n] - c->ref[3 * n], dy = s->y[n] - c->ref[3 * n + 1], dz = s->z[n] - c->ref[3 * n + 2];
    far |= dx * dx + dy * dy + dz * dz > lim2;
  }
  return far;
}

/* Where node n stands against face f: signed distance d along the face's
 * outward normal un, and the barycentric coordinates of its projection. */
static void node_face_geometry(const fdem_sim *s, int64_t n, int64_t f, double *d, double un[3], double lam[3])
{
  const int64_t *nd = &s->contact.face_node[3 * f];
  double a[3] = {s->x[nd[0]], s->y[nd[0]], s->z[nd[0]]};
  double e1[3] = {s->x[nd[1]] - a[0], s->y[nd[1]] - a[1], s->z[nd[1]] - a[2]};
  double e2[3] = {s->x[nd[2]] - a[0], s->y[nd[2]] - a[1], s->z[nd[2]] - a[2]};
  double N[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  double len2 = N[0] * N[0] + N[1] * N[1] + N[2] * N[2], inv = 1.0 / sqrt(len2);
  double r[3] = {s->x[n] - a[0], s->y[n] - a[1], s->z[n] - a[2]};
  for (int k = 0; k < 3; k++) un[k] = N[k] * inv;
  *d = r[0] * un[0] + r[1] * un[1] + r[2] * un[2];
  double q[3] = {r[0] - *d * un[0], r[1] - *d * un[1], r[2] - *d * un[2]};
  double c1[3] = {q[1] * e2[2] - q[2] * e2[1], q[2] * e2[0] - q[0] * e2[2], q[0] * e2[1] - q[1] * e2[0]};
  double c2[3] = {e1[1] * q[2] - e1[2] * q[1], e1[2] * q[0] - e1[0] * q[2], e1[0] * q[1] - e1[1] * q[0]};
  lam[1] = (c1[0] * N[0] + c1[1] * N[1] + c1[2] * N[2]) / len2;
  lam[2] = (c2[0] * N[0] + c2[1] * N[1] + c2[2] * N[2]) / len2;
  lam[0] = 1 - lam[1] - lam[2];
}

static double det3(const double a[3], const double b[3], const double c[3])
{
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* How far inside the face's own tet node n is, seen from the tet's other
 * faces: the smallest of its barycentric coordinates at f's three vertices
 * (negative: outside). A node behind f that is not inside f's tet is not
 * in contact with f (it sits behind a neighbour's face plane). */
static double inside_face_tet(const fdem_sim *s, int64_t n, int64_t f)
{
  const contact_state *c = &s->contact;
  const int64_t *tet = &s->model->tet[4 * c->face_tet[f]], *nd = &c->face_node[3 * f];
  const int32_t *at = &s->tet_node[4 * c->face_tet[f]]; /* where its corners are (a group's leader) */
  double p[4][3], q[3] = {s->x[n], s->y[n], s->z[n]};
  for (int k = 0; k < 4; k++) p[k][0] = s->x[at[k]], p[k][1] = s->y[at[k]], p[k][2] = s->z[at[k]];
  double e[3][3];
  for (int k = 0; k < 3; k++)
    for (int d = 0; d < 3; d++) e[k][d] = p[k + 1][d] - p[0][d];
  double vol = det3(e[0], e[1], e[2]), r[3] = {q[0] - p[0][0], q[1] - p[0][1], q[2] - p[0][2]};
  double b[4];
  b[1] = det3(r, e[1], e[2]) / vol;
  b[2] = det3(e[0], r, e[2]) / vol;
  b[3] = det3(e[0], e[1], r) / vol;
  b[0] = 1 - b[1] - b[2] - b[3];
  double m = INFINITY;
  for (int k = 0; k < 4; k++)
    if (tet[k] == nd[0] || tet[k] == nd[1] || tet[k] == nd[2]) m = fmin(m, b[k]);
  return m;
}

/* One contactor node and its candidate faces (pairs run r). The node
 * touches at most one face, so that a node on an edge or a vertex shared by
 * several faces is pushed once: the face it touched last step while that
 * stays valid (it keeps the face it came in through, not a side face it
 * reaches later, which would push a deep node out the wrong way), else the
 * one it is least deep behind (ties to the one its projection is most
 * inside of). Valid: behind the face, not deeper than DEPTH_FRACTION h_f,
 * inside the face's tet or within EDGE_FADE of barycentric distance beyond
 * its side planes (where the force fades to zero, so that it never switches
 * on at depth), and facing the node: a face can only press on a node whose
 * own surface looks the other way (FACING, above).
 * Forces go to the winning pair's 4 slots; returns the energy stored. */
static double node_forces(fdem_sim *s, int64_t r, int *touching)
{
  contact_state *c = &s->contact;
  int64_t p0 = c->run_start[r], p1 = c->run_start[r + 1], n = c->pair_node[p0], best = -1;
  double best_lmin = -EDGE_FADE, d = 0, un[3] = {0, 0, 0}, lam[3] = {0, 0, 0};
  const double *nn = &c->node_normal[3 * n];
  int kept = 0;
  for (int64_t p = p0; p < p1; p++) {
    double dp, up[3], lp[3];
    memset(&c->pair_force[12 * p], 0, 12 * sizeof(double));
    if (kept) continue;
    node_face_geometry(s, n, c->pair_face[p], &dp, up, lp);
    double hf = c->face_h[c->pair_face[p]];
    /* Round-off is not contact: faces left coplanar by a break sit at |d| ~ 1e-18 h. */
    if (dp >= -ON_PLANE * hf || dp < -DEPTH_FRACTION * hf) continue;
    int sided = nn[0] != 0 || nn[1] != 0 || nn[2] != 0;
    if (sided && up[0] * nn[0] + up[1] * nn[1] + up[2] * nn[2] > -FACING) continue;
    double lmin = inside_face_tet(s, n, c->pair_face[p]);
    if (lmin <= -EDGE_FADE) continue;
    int previous = c->pair_face[p] == c->node_face[n];
    double tie = 1e-3 * hf;
    int nearer = best < 0 || dp > d + tie || (dp > d - tie && lmin > best_lmin);
    if (!previous && !nearer) continue;
    best = p, best_lmin = lmin, d = dp, kept = previous;
    memcpy(un, up, sizeof un);
    memcpy(lam, lp, sizeof lam);
  }
  c->node_face[n] = best >= 0 ? c->pair_face[best] : -1;
  double *ft = &c->node_ft[3 * n];
  *touching = best >= 0;
  if (best < 0) {
    ft[0] = ft[1] = ft[2] = 0; /* apart: friction forgets */
    return 0;
  }
  /* Reaction spread over the face's vertices by the clamped projection. */
  double lsum = 0;
  for (int k = 0; k < 3; k++) lam[k] = fmax(lam[k], 0), lsum += lam[k];
  for (int k = 0; k < 3; k++) lam[k] /= lsum;
  double w = best_lmin >= 0 ? 1 : 1 + best_lmin / EDGE_FADE;
  const int64_t *nd = &c->face_node[3 * c->pair_face[best]];
  double kn = w * c->pair_k[2 * best], kt = w * c->pair_k[2 * best + 1], fn = kn * (-d);
  double vr[3] = {s->vx[n], s->vy[n], s->vz[n]};
  for (int k = 0; k < 3; k++) vr[0] -= lam[k] * s->vx[nd[k]], vr[1] -= lam[k] * s->vy[nd[k]], vr[2] -= lam[k] * s->vz[nd[k]];
  double vn = vr[0] * un[0] + vr[1] * un[1] + vr[2] * un[2], fo = ft[0] * un[0] + ft[1] * un[1] + ft[2] * un[2];
  /* Normal dashpot, a fraction of the spring's critical damping with the
   * pair's reduced mass (the node against the face point); it only pushes
   * (no pull as they part). Capped like the springs, shared among the
   * candidate pairs each of its nodes takes part in: at most
   * DASHPOT_CAP m_i / (count_i dt) for each of them, so that the dashpots
   * on a node add up to at most 2 DASHPOT_CAP m_i / dt over its row
   * (Gershgorin: half of the room the step leaves, stable_step.c), however
   * many contactors press one face vertex. */
  if (c->damping_ratio > 0) {
    double inv_mr = 1 / s->mass[n], share = INFINITY;
    for (int k = 0; k < 3; k++) inv_mr += lam[k] * lam[k] / s->mass[nd[k]];
    int64_t who[4] = {n, nd[0], nd[1], nd[2]};
    for (int k = 0; k < 4; k++) {
      int64_t row = c->node_row[who[k]], cnt = c->row_start[row + 1] - c->row_start[row];
      share = fmin(share, s->mass[who[k]] / (double)(cnt > 0 ? cnt : 1));
    }
    double mr = 1 / inv_mr, cd = fmin(2 * c->damping_ratio * sqrt(kn * mr), DASHPOT_CAP * share / s->dt);
    fn = fmax(fn - cd * vn, 0);
  }
  /* Coulomb with the weaker of the two surfaces' friction (the node's: the
   * lowest of its free faces'), the same whichever side presses. */
  double cap = fmin(c->face_mu[c->pair_face[best]], c->node_mu[n]) * fn, m2 = 0;
  for (int dim = 0; dim < 3; dim++) {
    ft[dim] = (ft[dim] - fo * un[dim]) - kt * s->dt_prev * (vr[dim] - vn * un[dim]);
    m2 += ft[dim] * ft[dim];
  }
  if (m2 > cap * cap) {
    double sc = m2 > 0 ? cap / sqrt(m2) : 0;
    for (int dim = 0; dim < 3; dim++) ft[dim] *= sc;
    m2 = cap * cap;
  }
  double *out = &c->pair_force[12 * best];
  for (int dim = 0; dim < 3; dim++) {
    double F = fn * un[dim] + ft[dim];
    out[dim] = F;
    for (int k = 0; k < 3; k++) out[3 + 3 * k + dim] = -lam[k] * F;
  }
  return 0.5 * kn * d * d + (kt > 0 ? 0.5 * m2 / kt : 0);
}

fdem_status contact_step(fdem_sim *s, int broke, fdem_error *err)
{
  contact_state *c = &s->contact;
  if (!c->enabled) return FDEM_OK;
  if (c->searches == 0) collect_active(s);
  if (broke) {
    add_new_breaks(s); /* the free set grows by the new faces only */
    c->need_search = 1;
  }
  if (!c->need_search && moved_too_far(s)) c->need_search = 1;
  if (c->need_search) {
    fdem_status st = search_active(s, err);
    if (st != FDEM_OK) return st;
  }
  const int64_t np = c->n_pairs;
  double stored = 0, work = 0;
  int64_t touching = 0;
  double dt_prev = s->step > 0 ? s->dt_prev : 0.0;
  const int64_t nr = c->n_runs;
#pragma omp parallel for reduction(+ : touching) schedule(static)
  for (int64_t r = 0; r < nr; r++) {
    int t;
    c->pair_scratch[r] = node_forces(s, r, &t);
    touching += t;
  }
  stored = nr ? det_sum(c->pair_scratch, nr, c->pair_blocks) : 0;
  /* Work of the contact forces on the nodes over the last step (trapezoid). */
#pragma omp parallel for schedule(static)
  for (int64_t p = 0; p < np; p++) {
    const double *F = &c->pair_force[12 * p];
    double *prev = &c->pair_prev[12 * p], w = 0;
    const int64_t *nd = &c->face_node[3 * c->pair_face[p]];
    int64_t who[4] = {c->pair_node[p], nd[0], nd[1], nd[2]};
    for (int k = 0; k < 4; k++) {
      double v[3] = {s->vx[who[k]], s->vy[who[k]], s->vz[who[k]]};
      for (int dim = 0; dim < 3; dim++) w += 0.5 * (prev[3 * k + dim] + F[3 * k + dim]) * v[dim];
    }
    memcpy(prev, F, 12 * sizeof(double));
    c->pair_scratch[p] = dt_prev * w;
  }
  work = np ? det_sum(c->pair_scratch, np, c->pair_blocks) : 0;
  c->work_on_nodes += work;
  c->stored = stored;
  c->touching = touching;
  return FDEM_OK;
}

/* Adds node n's contact force to f. */
void contact_gather(const fdem_sim *s, int64_t n, double f[3])
{
  const contact_state *c = &s->contact;
  if (!c->enabled) return;
  int32_t r = c->node_row[n];
  if (r < 0) return;
  for (int64_t i = c->row_start[r]; i < c->row_start[r + 1]; i++) {
    const double *F = &c->pair_force[3 * c->gather_list[i]];
    f[0] += F[0], f[1] += F[1], f[2] += F[2];
  }
}

/* Energy taken by contact so far: stored in the penalties plus dissipated by friction. */
double contact_energy(const fdem_sim *s) { return s->contact.enabled ? -s->contact.work_on_nodes : 0; }
