/* The FDEM topology: which tetrahedra share nodes and where crack elements go.
 *
 * Start with every tetrahedron owning its four corners. Sort all faces so the
 * two sides of each internal face meet. A face between two breakable tets
 * becomes a crack element and keeps its corners apart; across every other
 * internal face the corners are merged (union-find). The roots of the merged
 * sets are the model's nodes. So "all breakable" gives four nodes per tet,
 * "none" gives the input mesh back, and a mixed region splits exactly where
 * rock may break, with crack elements nowhere else. At the edge of the
 * breakable region a crack element may share one or two of its vertex pairs
 * with the continuum (see make_cracks). A face on one of the scene's
 * initial cracks is a crack element too, breakable region or not: the nodes
 * split across the disc and merge around its rim (the crack front).
 *
 * Tetrahedra are first renumbered along a Z-order (Morton) curve of their
 * centroids and nodes are numbered in order of first use, so that elements
 * close in space are close in memory (several-fold faster kernels,
 * ../shared/reference/performance.md).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fdem/mesh.h"

const int fdem_tet_face_corners[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

/* ---- breakable region ------------------------------------------------------ */

static double point_triangle_distance2(const double p[3], const double a[3], const double b[3], const double c[3])
{
  /* Ericson, Real-Time Collision Detection, 5.1.5 (closest point on triangle). */
  double ab[3], ac[3], ap[3], q[3];
  for (int k = 0; k < 3; k++) ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k];
#define DOT(u, v) ((u)[0] * (v)[0] + (u)[1] * (v)[1] + (u)[2] * (v)[2])
  double d1 = DOT(ab, ap), d2 = DOT(ac, ap);
  if (d1 <= 0 && d2 <= 0) { memcpy(q, a, sizeof q); goto done; }
  double bp[3];
  for (int k = 0; k < 3; k++) bp[k] = p[k] - b[k];
  double d3 = DOT(ab, bp), d4 = DOT(ac, bp);
  if (d3 >= 0 && d4 <= d3) { memcpy(q, b, sizeof q); goto done; }
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    double v = d1 / (d1 - d3);
    for (int k = 0; k < 3; k++) q[k] = a[k] + v * ab[k];
    goto done;
  }
  double cp[3];
  for (int k = 0; k < 3; k++) cp[k] = p[k] - c[k];
  double d5 = DOT(ab, cp), d6 = DOT(ac, cp);
  if (d6 >= 0 && d5 <= d6) { memcpy(q, c, sizeof q); goto done; }
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    double w = d2 / (d2 - d6);
    for (int k = 0; k < 3; k++) q[k] = a[k] + w * ac[k];
    goto done;
  }
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    for (int k = 0; k < 3; k++) q[k] = b[k] + w * (c[k] - b[k]);
    goto done;
  }
  {
    double den = 1.0 / (va + vb + vc), v = vb * den, w = vc * den;
    for (int k = 0; k < 3; k++) q[k] = a[k] + ab[k] * v + ac[k] * w;
  }
done:;
  double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
  return DOT(d, d);
#undef DOT
}

static void tet_centroid(const fdem_mesh *m, int64_t t, double c[3])
{
  c[0] = c[1] = c[2] = 0;
  for (int k = 0; k < 4; k++)
    for (int d = 0; d < 3; d++) c[d] += 0.25 * m->xyz[3 * m->tets[4 * t + k] + d];
}

/* Centroid within `distance` of the named surfaces. Each triangle is skipped
 * early when its bounding sphere is already farther than the best so far. */
static void flag_by_distance(const fdem_mesh *m, const fdem_breakable *b, uint8_t *flags)
{
  int64_t nt = 0;
  for (int64_t i = 0; i < m->n_tris; i++)
    for (int g = 0; g < b->count; g++)
      if (!strcmp(m->surface_names[m->tri_surface[i]], b->names[g])) {
        nt++;
        break;
      }
  int64_t *sel = malloc((size_t)(nt + 1) * sizeof *sel);
  double *sphere = malloc((size_t)(nt + 1) * 4 * sizeof *sphere);
  if (!sel || !sphere) {
    free(sel);
    free(sphere);
    memset(flags, 1, (size_t)m->n_tets); /* degrade safely: more breakable, never a crash */
    return;
  }
  nt = 0;
  for (int64_t i = 0; i < m->n_tris; i++)
    for (int g = 0; g < b->count; g++)
      if (!strcmp(m->surface_names[m->tri_surface[i]], b->names[g])) {
        double *s = &sphere[4 * nt];
        s[0] = s[1] = s[2] = 0;
        for (int k = 0; k < 3; k++)
          for (int d = 0; d < 3; d++) s[d] += m->xyz[3 * m->tris[3 * i + k] + d] / 3;
        double r2 = 0;
        for (int k = 0; k < 3; k++) {
          const double *v = &m->xyz[3 * m->tris[3 * i + k]];
          double dd = (v[0] - s[0]) * (v[0] - s[0]) + (v[1] - s[1]) * (v[1] - s[1]) + (v[2] - s[2]) * (v[2] - s[2]);
          if (dd > r2) r2 = dd;
        }
        s[3] = sqrt(r2);
        sel[nt++] = i;
        break;
      }
  double lim2 = b->distance * b->distance;
#pragma omp parallel for schedule(dynamic, 256)
  for (int64_t t = 0; t < m->n_tets; t++) {
    double c[3], best = INFINITY;
    tet_centroid(m, t, c);
    for (int64_t j = 0; j < nt && best > 0; j++) {
      const double *s = &sphere[4 * j];
      double dc = sqrt((c[0] - s[0]) * (c[0] - s[0]) + (c[1] - s[1]) * (c[1] - s[1]) + (c[2] - s[2]) * (c[2] - s[2]));
      double lower = dc - s[3];
      if (lower > 0 && lower * lower >= best) continue;
      const int64_t *tri = &m->tris[3 * sel[j]];
      double d2 = point_triangle_distance2(c, &m->xyz[3 * tri[0]], &m->xyz[3 * tri[1]], &m->xyz[3 * tri[2]]);
      if (d2 < best) best = d2;
    }
    int inside = 1;
    for (int k = 0; k < 3 && b->has_clip; k++) inside &= c[k] >= b->clip_min[k] && c[k] <= b->clip_max[k];
    flags[t] = best <= lim2 && inside;
  }
  free(sel);
  free(sphere);
}

fdem_status fdem_breakable_flags(const fdem_mesh *m, const fdem_scene *s, uint8_t *flags, fdem_error *err)
{
  const fdem_breakable *b = &s->breakable;
  switch (b->type) {
  case FDEM_BREAK_NONE: memset(flags, 0, (size_t)m->n_tets); break;
  case FDEM_BREAK_ALL: memset(flags, 1, (size_t)m->n_tets); break;
  case FDEM_BREAK_VOLUMES:
    for (int64_t t = 0; t < m->n_tets; t++) {
      flags[t] = 0;
      for (int g = 0; g < b->count; g++)
        if (m->tet_volume[t] >= 0 && !strcmp(m->volume_names[m->tet_volume[t]], b->names[g])) flags[t] = 1;
    }
    break;
  case FDEM_BREAK_DISTANCE:
    for (int g = 0; g < b->count; g++)
      if (fdem_mesh_find_surface(m, b->names[g]) < 0)
        return fdem_fail(err, FDEM_ERR_INVALID_SCENE, "/breakable/surfaces/%d: the mesh has no surface \"%s\"", g,
                         b->names[g]);
    flag_by_distance(m, b, flags);
    break;
  }
  return FDEM_OK;
}

/* ---- Z-order renumbering ----------------------------------------------------- */

static uint64_t spread_bits(uint64_t x)
{
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

typedef struct {
  uint64_t key;
  int64_t index;
} keyed;

static int cmp_keyed(const void *a, const void *b)
{
  const keyed *x = a, *y = b;
  if (x->key != y->key) return x->key < y->key ? -1 : 1;
  return (x->index > y->index) - (x->index < y->index); /* stable: deterministic order */
}

static keyed *morton_order(const fdem_mesh *m)
{
  keyed *order = malloc((size_t)m->n_tets * sizeof *order);
  if (!order) return NULL;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int64_t i = 0; i < m->n_nodes; i++)
    for (int d = 0; d < 3; d++) {
      lo[d] = fmin(lo[d], m->xyz[3 * i + d]);
      hi[d] = fmax(hi[d], m->xyz[3 * i + d]);
    }
  double span = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
  double scale = span > 0 ? 2097151.0 / span : 0;
  for (int64_t t = 0; t < m->n_tets; t++) {
    double c[3];
    tet_centroid(m, t, c);
    uint64_t key = 0;
    for (int d = 0; d < 3; d++) key |= spread_bits((uint64_t)((c[d] - lo[d]) * scale)) << d;
    order[t] = (keyed){key, t};
  }
  qsort(order, (size_t)m->n_tets, sizeof *order, cmp_keyed);
  return order;
}

/* ---- union-find over corners ----------------------------------------------------- */

static int64_t find_root(int64_t *parent, int64_t x)
{
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

static void unite(int64_t *parent, int64_t a, int64_t b)
{
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a == b) return;
  if (a < b) parent[b] = a; /* smaller index wins: the result is independent of visit order */
  else parent[a] = b;
}

typedef struct {
  int64_t v[3]; /* sorted mesh node ids */
  int64_t corner_face; /* 4 * tet + local face */
} face_key;

static int cmp_face(const void *a, const void *b)
{
  const face_key *x = a, *y = b;
  for (int k = 0; k < 3; k++)
    if (x->v[k] != y->v[k]) return x->v[k] < y->v[k] ? -1 : 1;
  return (x->corner_face > y->corner_face) - (x->corner_face < y->corner_face);
}

static void sort3(int64_t v[3])
{
  int64_t t;
  if (v[0] > v[1]) t = v[0], v[0] = v[1], v[1] = t;
  if (v[1] > v[2]) t = v[1], v[1] = v[2], v[2] = t;
  if (v[0] > v[1]) t = v[0], v[0] = v[1], v[1] = t;
}

static double signed_volume6(const double *a, const double *b, const double *c, const double *d)
{
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

/* The scene's initial crack that face v (mesh nodes) lies on, or -1: its
 * three vertices in the disc's plane (1e-6 of the face's size) and within
 * its radius. */
static int initial_crack_of(const fdem_mesh *m, const fdem_scene *s, const int64_t v[3])
{
  for (int i = 0; i < s->initial_crack_count; i++) {
    const fdem_initial_crack *ic = &s->initial_cracks[i];
    if (ic->surface[0]) continue; /* a named surface: marked by its triangles */
    double size = 0;
    for (int a = 0; a < 3; a++)
      for (int d = 0; d < 3; d++) size = fmax(size, fabs(m->xyz[3 * v[a] + d] - m->xyz[3 * v[(a + 1) % 3] + d]));
    int on = 1;
    for (int a = 0; a < 3 && on; a++) {
      double r[3], h = 0, rr = 0;
      for (int d = 0; d < 3; d++) r[d] = m->xyz[3 * v[a] + d] - ic->center[d], h += r[d] * ic->normal[d];
      for (int d = 0; d < 3; d++) rr += (r[d] - h * ic->normal[d]) * (r[d] - h * ic->normal[d]);
      on = fabs(h) <= 1e-6 * size && sqrt(rr) <= ic->radius + 1e-6 * size;
    }
    if (on) return i;
  }
  return -1;
}

/* pair_crack holds 2 + an entry's index and face_joint the index, both in int8. */
_Static_assert(FDEM_MAX_INITIAL_CRACKS + 2 <= 127, "initial cracks and joints must fit the int8 face marks");

typedef struct {
  keyed *order;
  int64_t *corner;   /* 4 per (renumbered) tet: mesh node ids, positively oriented */
  int64_t *parent;   /* union-find over corners */
  face_key *faces;
  uint8_t *brk;      /* breakable flag per renumbered tet */
  int8_t *pair_crack;/* per sorted face that starts a pair: 1 + its initial crack, 1 breakable, 0 glued */
  int8_t *face_joint;/* per sorted face: the joint on a named surface it belongs to, or -1 */
  int64_t *node_of_root;
} build_scratch;

static void scratch_free(build_scratch *b)
{
  free(b->order);
  free(b->corner);
  free(b->parent);
  free(b->faces);
  free(b->brk);
  free(b->pair_crack);
  free(b->face_joint);
  free(b->node_of_root);
}

/* Corner (0..3) of tet t that sits on mesh node v. */
static int corner_at(const int64_t *corner, int64_t t, int64_t v)
{
  for (int k = 0; k < 4; k++)
    if (corner[4 * t + k] == v) return k;
  return -1;
}

/* How messages name a mesh's nodes and tets: by the mesh file's tags when it
 * was read from one (what the user can find in the file), else by index. */
static long long node_label(const fdem_mesh *m, int64_t v) { return m->node_tag ? m->node_tag[v] : v; }

static void describe_tet(const fdem_mesh *m, int64_t t, char *out, size_t n)
{
  const int64_t *c = &m->tets[4 * t];
  if (m->tet_tag)
    snprintf(out, n, "element %lld of the mesh file (node tags %lld %lld %lld %lld)", (long long)m->tet_tag[t],
             node_label(m, c[0]), node_label(m, c[1]), node_label(m, c[2]), node_label(m, c[3]));
  else
    snprintf(out, n, "tetrahedron %lld (nodes %lld %lld %lld %lld)", (long long)t, (long long)c[0], (long long)c[1],
             (long long)c[2], (long long)c[3]);
}

static void describe_face(const fdem_mesh *m, const int64_t v[3], char *out, size_t n)
{
  snprintf(out, n, "face (%s %lld %lld %lld)", m->node_tag ? "node tags" : "nodes", node_label(m, v[0]),
           node_label(m, v[1]), node_label(m, v[2]));
}

static fdem_status renumber_and_orient(const fdem_mesh *m, const uint8_t *flags, build_scratch *b, fdem_model *out,
                                       fdem_error *err)
{
  int64_t nt = m->n_tets;
  for (int64_t i = 0; i < nt; i++) {
    int64_t t = b->order[i].index;
    int64_t *c = &b->corner[4 * i];
    char what[200];
    for (int k = 0; k < 4; k++) {
      c[k] = m->tets[4 * t + k];
      if (c[k] < 0 || c[k] >= m->n_nodes)
        return fdem_fail(err, FDEM_ERR_TOPOLOGY, "tetrahedron %lld refers to node %lld, outside 0..%lld",
                         (long long)t, (long long)c[k], (long long)m->n_nodes - 1);
    }
    for (int a = 0; a < 4; a++)
      for (int d = a + 1; d < 4; d++)
        if (c[a] == c[d]) {
          describe_tet(m, t, what, sizeof what);
          return fdem_fail(err, FDEM_ERR_TOPOLOGY, "%s uses a node twice", what);
        }
    double v6 = signed_volume6(&m->xyz[3 * c[0]], &m->xyz[3 * c[1]], &m->xyz[3 * c[2]], &m->xyz[3 * c[3]]);
    double e2 = 0; /* scale for the degeneracy test: the longest edge */
    for (int a = 0; a < 4; a++)
      for (int d = a + 1; d < 4; d++) {
        double l2 = 0;
        for (int k = 0; k < 3; k++) l2 += (m->xyz[3 * c[d] + k] - m->xyz[3 * c[a] + k]) * (m->xyz[3 * c[d] + k] - m->xyz[3 * c[a] + k]);
        e2 = l2 > e2 ? l2 : e2;
      }
    if (!(fabs(v6) > 1e-12 * e2 * sqrt(e2))) {
      describe_tet(m, t, what, sizeof what);
      return fdem_fail(err, FDEM_ERR_TOPOLOGY, "%s has zero volume", what);
    }
    if (v6 < 0) {
      int64_t tmp = c[1];
      c[1] = c[2];
      c[2] = tmp;
    }
    b->brk[i] = flags[t];
    out->tet_origin[i] = t;
    out->tet_volume[i] = m->tet_volume ? m->tet_volume[t] : -1;
    out->tet_breakable[i] = flags[t];
  }
  return FDEM_OK;
}

/* The first of the sorted faces with triangle tri's nodes, or -1. */
static int64_t find_sorted_face(const build_scratch *b, int64_t nf, const int64_t tri[3])
{
  face_key key = {.v = {tri[0], tri[1], tri[2]}, .corner_face = -1};
  sort3(key.v);
  int64_t lo = 0, hi = nf;
  while (lo < hi) { /* first face >= key */
    int64_t mid = (lo + hi) / 2;
    if (cmp_face(&b->faces[mid], &key) < 0) lo = mid + 1;
    else hi = mid;
  }
  return lo < nf && !memcmp(b->faces[lo].v, key.v, sizeof key.v) ? lo : -1;
}

/* Joints on named surfaces of the mesh: each triangle of the surface must
 * be a face between two tetrahedra (a joint lies inside the rock); of two
 * surface joints naming a face the first takes it (and match_faces gives
 * it to a plane listed before). */
static fdem_status mark_surface_joints(const fdem_mesh *m, const fdem_scene *s, build_scratch *b, int64_t nf,
                                       fdem_error *err)
{
  for (int64_t i = 0; i < nf; i++) b->face_joint[i] = -1;
  for (int c = 0; c < s->initial_crack_count; c++) {
    const fdem_initial_crack *ic = &s->initial_cracks[c];
    int surf = ic->surface[0] ? fdem_mesh_find_surface(m, ic->surface) : -1;
    if (!ic->surface[0]) continue;
    if (surf < 0)
      return fdem_fail(err, FDEM_ERR_INVALID_SCENE, "%s/surface: the mesh has no surface named \"%s\"", ic->where,
                       ic->surface);
    for (int64_t t = 0; t < m->n_tris; t++) {
      if (m->tri_surface[t] != surf) continue;
      const int64_t *tri = &m->tris[3 * t];
      int64_t f = find_sorted_face(b, nf, tri);
      char what[120];
      describe_face(m, tri, what, sizeof what);
      if (f < 0)
        return fdem_fail(err, FDEM_ERR_TOPOLOGY, "%s/surface: the triangle %s of surface \"%s\" is not a face of any "
                         "tetrahedron", ic->where, what, ic->surface);
      if (f + 1 >= nf || memcmp(b->faces[f].v, b->faces[f + 1].v, sizeof b->faces[f].v))
        return fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                         "%s/surface: surface \"%s\" has the triangle %s on the model's boundary; a joint is a "
                         "surface inside the rock, between two tetrahedra that share its nodes (between separately "
                         "meshed bodies, name their volumes in /contact instead)", ic->where, ic->surface, what);
      if (b->face_joint[f] < 0) b->face_joint[f] = (int8_t)c;
    }
  }
  return FDEM_OK;
}

/* Faces on the model's boundary (unpaired) that lie on plane i: why a plane
 * with no crack elements has none. */
static int64_t boundary_faces_on(const fdem_mesh *m, const fdem_scene *s, const build_scratch *b, int i)
{
  int64_t nf = 4 * m->n_tets, n = 0;
  for (int64_t f = 0; f < nf; f++) {
    int same_prev = f > 0 && !memcmp(b->faces[f].v, b->faces[f - 1].v, sizeof b->faces[f].v);
    int same_next = f + 1 < nf && !memcmp(b->faces[f].v, b->faces[f + 1].v, sizeof b->faces[f].v);
    if (!same_prev && !same_next && initial_crack_of(m, s, b->faces[f].v) == i) n++;
  }
  return n;
}

/* Sorted faces; glue corners across faces that are not crack elements. */
static fdem_status match_faces(const fdem_mesh *m, const fdem_scene *s, build_scratch *b, int64_t *n_cracks,
                               fdem_error *err)
{
  int64_t nt = m->n_tets, nf = 4 * nt;
  for (int64_t i = 0; i < nf; i++) {
    int64_t t = i / 4;
    int f = (int)(i % 4);
    face_key *k = &b->faces[i];
    for (int j = 0; j < 3; j++) k->v[j] = b->corner[4 * t + fdem_tet_face_corners[f][j]];
    sort3(k->v);
    k->corner_face = i;
  }
  qsort(b->faces, (size_t)nf, sizeof *b->faces, cmp_face);
  fdem_status st = mark_surface_joints(m, s, b, nf, err);
  if (st != FDEM_OK) return st;
  for (int64_t i = 0; i < 4 * nt; i++) b->parent[i] = i;
  *n_cracks = 0;
  for (int64_t i = 0; i + 1 < nf; i++) {
    if (memcmp(b->faces[i].v, b->faces[i + 1].v, sizeof b->faces[i].v)) continue;
    if (i + 2 < nf && !memcmp(b->faces[i].v, b->faces[i + 2].v, sizeof b->faces[i].v)) {
      char what[120];
      describe_face(m, b->faces[i].v, what, sizeof what);
      return fdem_fail(err, FDEM_ERR_TOPOLOGY, "%s is shared by more than two tetrahedra (overlapping or duplicated "
                       "elements)", what);
    }
    int64_t ta = b->faces[i].corner_face / 4, tb = b->faces[i + 1].corner_face / 4;
    /* The first entry of the list that the face lies on: a plane or a named surface. */
    int on_plane = initial_crack_of(m, s, b->faces[i].v), on_surface = b->face_joint[i];
    int ic = on_surface < 0 ? on_plane : on_plane < 0 || on_surface < on_plane ? on_surface : on_plane;
    b->pair_crack[i] = (int8_t)(ic >= 0 ? 2 + ic : b->brk[ta] && b->brk[tb]);
    if (b->pair_crack[i]) {
      (*n_cracks)++;
    } else {
      for (int j = 0; j < 3; j++) {
        int64_t v = b->faces[i].v[j];
        unite(b->parent, 4 * ta + corner_at(b->corner, ta, v), 4 * tb + corner_at(b->corner, tb, v));
      }
    }
    i++; /* the pair is consumed */
  }
  return FDEM_OK;
}

/* Model nodes in order of first use by the (Z-ordered) tets. With adaptive
 * insertion, dormant crack elements tie the copies of a mesh node into a
 * group that moves as one node, led by its lowest copy, and the tets read
 * the leader's position (group_gather.c). So the mesh nodes are numbered
 * in chunks of NUMBER_CHUNK, in the order of their first use: a chunk's
 * first copies, then its other copies, those of one mesh node together.
 * Until faces are released the leaders fill whole cache lines, as the
 * continuum's nodes would, and a group stepped member by member (one on a
 * surface, or at a live element) finds its members within a chunk of its
 * leader (256 x 6-10 copies, 12-20 kB an array). With one block of all the first copies and one of all the
 * others the members lay a whole array apart: the Brazilian disc, whose
 * groups are nearly all on a surface, spent twice as long in the node pass
 * on two threads (docs/performance.md). */
#define NUMBER_CHUNK 256 /* mesh nodes: 16 to 1,024 measured alike (docs/performance.md) */

static fdem_status number_nodes(const fdem_mesh *m, const fdem_scene *s, build_scratch *b, fdem_model *out,
                                fdem_error *err)
{
  int64_t nc = 4 * m->n_tets, n = 0;
  for (int64_t i = 0; i < nc; i++) b->node_of_root[i] = -1;
  /* At most one block per mesh node's chunk or per SUM_BLOCK_NODES copies. */
  out->node_block_start = malloc((size_t)(m->n_nodes + nc / FDEM_NODE_SUM_BLOCK + 2) * sizeof *out->node_block_start);
  if (!out->node_block_start) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory numbering nodes");
  out->node_block_start[0] = 0, out->n_node_blocks = 0;
  if (s->breakable.adaptive) {
    int64_t nv = m->n_nodes, *rank = malloc((size_t)(nv + 1) * sizeof *rank);
    int64_t *first = malloc((size_t)(nv + 1) * sizeof *first), *other = calloc((size_t)nv + 1, sizeof *other);
    if (!rank || !first || !other) {
      free(rank);
      free(first);
      free(other);
      return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory numbering nodes");
    }
    int64_t used = 0;
    for (int64_t v = 0; v < nv; v++) rank[v] = -1;
    for (int64_t i = 0; i < nc; i++) { /* the rank of each mesh node's first use; its other copies counted */
      int64_t r = find_root(b->parent, i), v = b->corner[i];
      if (rank[v] < 0) rank[v] = used++, b->node_of_root[r] = 1;
      if (b->node_of_root[r] < 0) b->node_of_root[r] = 0, other[rank[v]]++;
    }
    for (int64_t c0 = 0, at = 0; c0 < used; c0 += NUMBER_CHUNK) { /* where each rank's copies go */
      int64_t c1 = c0 + NUMBER_CHUNK < used ? c0 + NUMBER_CHUNK : used, next = at + (c1 - c0);
      for (int64_t k = c0; k < c1; k++) {
        int64_t count = other[k];
        first[k] = at + (k - c0), other[k] = next, next += count;
      }
      at = next;
      out->node_block_start[++out->n_node_blocks] = at; /* the chunk's end: its block's */
    }
    for (int64_t i = 0; i < nc; i++) b->node_of_root[i] = -1;
    for (int64_t i = 0; i < nc; i++) {
      int64_t r = find_root(b->parent, i), k = rank[b->corner[i]];
      if (b->node_of_root[r] >= 0) continue;
      b->node_of_root[r] = first[k] >= 0 ? first[k] : other[k]++;
      first[k] = -1, n++;
    }
    free(rank);
    free(first);
    free(other);
  } else {
    for (int64_t i = 0; i < nc; i++) {
      int64_t r = find_root(b->parent, i);
      if (b->node_of_root[r] < 0) b->node_of_root[r] = n++;
    }
    for (int64_t k = 0; k * FDEM_NODE_SUM_BLOCK < n; k++)
      out->node_block_start[++out->n_node_blocks] = (k + 1) * FDEM_NODE_SUM_BLOCK < n ? (k + 1) * FDEM_NODE_SUM_BLOCK : n;
  }
  out->n_nodes = n;
  out->x0 = malloc((size_t)n * sizeof(double));
  out->y0 = malloc((size_t)n * sizeof(double));
  out->z0 = malloc((size_t)n * sizeof(double));
  out->node_origin = malloc((size_t)n * sizeof(int64_t));
  if (!out->x0 || !out->y0 || !out->z0 || !out->node_origin)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld nodes", (long long)n);
  for (int64_t i = 0; i < nc; i++) {
    int64_t id = b->node_of_root[find_root(b->parent, i)], v = b->corner[i];
    out->tet[i] = id;
    out->node_origin[id] = v;
    out->x0[id] = m->xyz[3 * v];
    out->y0[id] = m->xyz[3 * v + 1];
    out->z0[id] = m->xyz[3 * v + 2];
  }
  return FDEM_OK;
}

static fdem_status make_cracks(const fdem_mesh *m, const fdem_scene *s, build_scratch *b, fdem_model *out)
{
  int64_t nf = 4 * m->n_tets, n = 0;
  for (int64_t i = 0; i + 1 < nf; i++) {
    if (memcmp(b->faces[i].v, b->faces[i + 1].v, sizeof b->faces[i].v)) continue;
    int64_t fa = b->faces[i].corner_face, fb = b->faces[i + 1].corner_face;
    int64_t ta = fa / 4, tb = fb / 4;
    int kind = b->pair_crack[i];
    i++;
    if (!kind) continue;
    fdem_crack_element *ce = &out->cracks[n];
    ce->initial = (int8_t)(kind - 2);
    ce->open = (int8_t)(ce->initial >= 0 && s->initial_cracks[ce->initial].open);
    ce->tet[0] = ta;
    ce->tet[1] = tb;
    ce->local[0] = (int8_t)(fa % 4);
    ce->local[1] = (int8_t)(fb % 4);
    for (int k = 0; k < 3; k++) {
      int ca = fdem_tet_face_corners[fa % 4][k];
      int64_t v = b->corner[4 * ta + ca];
      ce->node[0][k] = out->tet[4 * ta + ca];
      ce->node[1][k] = out->tet[4 * tb + corner_at(b->corner, tb, v)];
    }
    /* Where the breakable region meets the continuum, glued faces around a
     * vertex can merge both sides' corners there: that vertex of the crack is
     * pinned (a crack front that cannot move into unbreakable rock). With all
     * three vertices merged the face can never open; it is glued, not cracked. */
    int shared = 0;
    for (int k = 0; k < 3; k++) shared += ce->node[0][k] == ce->node[1][k];
    if (shared < 3) n++;
  }
  out->n_cracks = n;
  return FDEM_OK;
}

/* Crack elements in the order of their first tet (Z-order), so that the node
 * gather reads crack slots close to the tet corners it reads anyway. */
static int cmp_crack(const void *a, const void *b)
{
  const fdem_crack_element *x = a, *y = b;
  if (x->tet[0] != y->tet[0]) return x->tet[0] < y->tet[0] ? -1 : 1;
  return (x->local[0] > y->local[0]) - (x->local[0] < y->local[0]);
}

static fdem_status make_surfaces(const fdem_mesh *m, build_scratch *b, fdem_model *out, fdem_error *err)
{
  int64_t nf = 4 * m->n_tets;
  out->n_surfaces = m->n_surfaces;
  out->surface_names = calloc((size_t)m->n_surfaces + 1, FDEM_NAME_MAX);
  out->surface_offset = calloc((size_t)m->n_surfaces + 1, sizeof(int64_t));
  out->faces = malloc((size_t)(m->n_tris + 1) * sizeof *out->faces);
  if (!out->surface_names || !out->surface_offset || !out->faces) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  if (m->n_surfaces) memcpy(out->surface_names, m->surface_names, (size_t)m->n_surfaces * FDEM_NAME_MAX);
  int32_t *listed = malloc((size_t)(nf + 1) * sizeof *listed); /* the last surface that listed each face */
  if (!listed) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  for (int64_t i = 0; i < nf; i++) listed[i] = -1;
  int64_t n = 0;
  for (int s = 0; s < m->n_surfaces; s++) {
    out->surface_offset[s] = n;
    for (int64_t i = 0; i < m->n_tris; i++) {
      if (m->tri_surface[i] != s) continue;
      const int64_t *tri = &m->tris[3 * i];
      int64_t at = find_sorted_face(b, nf, tri), cf = at < 0 ? -1 : b->faces[at].corner_face;
      if (cf < 0) {
        free(listed);
        char what[120];
        describe_face(m, tri, what, sizeof what);
        return fdem_fail(err, FDEM_ERR_TOPOLOGY, "the triangle %s of surface \"%s\" is not a face of any tetrahedron",
                         what, m->surface_names[s]);
      }
      if (listed[cf] == s) continue; /* a triangle listed twice in one surface (exported twice): one face */
      listed[cf] = s;
      fdem_face *f = &out->faces[n++];
      f->tet = cf / 4;
      f->local = (int)(cf % 4);
      f->interior = at + 1 < nf && !memcmp(b->faces[at + 1].v, b->faces[at].v, sizeof b->faces[at].v);
      for (int k = 0; k < 3; k++) f->node[k] = out->tet[4 * f->tet + fdem_tet_face_corners[f->local][k]];
    }
  }
  free(listed);
  out->surface_offset[m->n_surfaces] = n;
  int64_t boundary = 0;
  for (int pass = 0; pass < 2; pass++) {
    boundary = 0;
    for (int64_t i = 0; i < nf; i++) {
      int same_prev = i > 0 && !memcmp(b->faces[i].v, b->faces[i - 1].v, sizeof b->faces[i].v);
      int same_next = i + 1 < nf && !memcmp(b->faces[i].v, b->faces[i + 1].v, sizeof b->faces[i].v);
      if (same_prev || same_next) continue;
      if (pass == 1) {
        fdem_face *f = &out->boundary[boundary];
        f->tet = b->faces[i].corner_face / 4;
        f->local = (int)(b->faces[i].corner_face % 4);
        f->interior = 0;
        for (int k = 0; k < 3; k++) f->node[k] = out->tet[4 * f->tet + fdem_tet_face_corners[f->local][k]];
      }
      boundary++;
    }
    if (pass == 0) {
      out->boundary = malloc((size_t)(boundary + 1) * sizeof *out->boundary);
      if (!out->boundary) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
    }
  }
  out->n_boundary_faces = boundary;
  return FDEM_OK;
}

fdem_status fdem_model_build(const fdem_mesh *m, const fdem_scene *s, fdem_model *out, fdem_error *err)
{
  memset(out, 0, sizeof *out);
  if (m->n_tets <= 0) return fdem_fail(err, FDEM_ERR_TOPOLOGY, "the mesh has no tetrahedra");
  int64_t nt = m->n_tets;
  build_scratch b = {0};
  uint8_t *flags = malloc((size_t)nt);
  b.order = morton_order(m);
  b.corner = malloc((size_t)(4 * nt) * sizeof *b.corner);
  b.parent = malloc((size_t)(4 * nt) * sizeof *b.parent);
  b.faces = malloc((size_t)(4 * nt) * sizeof *b.faces);
  b.brk = malloc((size_t)nt);
  b.pair_crack = calloc((size_t)(4 * nt), 1);
  b.face_joint = malloc((size_t)(4 * nt));
  b.node_of_root = malloc((size_t)(4 * nt) * sizeof *b.node_of_root);
  out->n_tets = nt;
  out->tet = malloc((size_t)(4 * nt) * sizeof *out->tet);
  out->tet_origin = malloc((size_t)nt * sizeof *out->tet_origin);
  out->tet_volume = malloc((size_t)nt * sizeof *out->tet_volume);
  out->tet_breakable = malloc((size_t)nt);
  fdem_status st = FDEM_OK;
  if (!flags || !b.order || !b.corner || !b.parent || !b.faces || !b.brk || !b.pair_crack || !b.face_joint || !b.node_of_root || !out->tet ||
      !out->tet_origin || !out->tet_volume || !out->tet_breakable)
    st = fdem_fail(err, FDEM_ERR_NOMEM, "out of memory building the topology of %lld tetrahedra", (long long)nt);
  if (st == FDEM_OK) st = fdem_breakable_flags(m, s, flags, err);
  if (st == FDEM_OK) st = renumber_and_orient(m, flags, &b, out, err);
  int64_t n_cracks = 0;
  if (st == FDEM_OK) st = match_faces(m, s, &b, &n_cracks, err);
  if (st == FDEM_OK) st = number_nodes(m, s, &b, out, err);
  if (st == FDEM_OK) {
    out->cracks = malloc((size_t)(n_cracks + 1) * sizeof *out->cracks);
    if (!out->cracks) st = fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for %lld crack elements", (long long)n_cracks);
  }
  if (st == FDEM_OK) st = make_cracks(m, s, &b, out);
  if (st == FDEM_OK) qsort(out->cracks, (size_t)out->n_cracks, sizeof *out->cracks, cmp_crack);
  for (int i = 0; st == FDEM_OK && i < s->initial_crack_count; i++) {
    int64_t on = 0;
    for (int64_t c = 0; c < out->n_cracks; c++) on += out->cracks[c].initial == i;
    const char *shape = isfinite(s->initial_cracks[i].radius) ? "disc" : "plane";
    if (on == 0 && s->initial_cracks[i].surface[0])
      st = fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                     "%s/surface: no crack element on surface \"%s\" (its faces belong to a joint or initial crack "
                     "listed before it, or their vertices are all held by unbreakable rock)",
                     s->initial_cracks[i].where, s->initial_cracks[i].surface);
    else if (on == 0 && boundary_faces_on(m, s, &b, i) > 0)
      st = fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                     "%s: the %s lies on the model's boundary, not inside the rock (move it inside, or drop it: the "
                     "boundary is free already)", s->initial_cracks[i].where, shape);
    else if (on == 0)
      st = fdem_fail(err, FDEM_ERR_INVALID_SCENE,
                     "%s: no element faces lie on this %s (a generated mesh embeds it; an imported mesh needs faces on "
                     "it)", s->initial_cracks[i].where, shape);
  }
  if (st == FDEM_OK) st = make_surfaces(m, &b, out, err);
  if (st == FDEM_OK) {
    out->n_volumes = m->n_volumes;
    out->volume_names = calloc((size_t)m->n_volumes + 1, FDEM_NAME_MAX);
    if (!out->volume_names) st = fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
    else if (m->n_volumes) memcpy(out->volume_names, m->volume_names, (size_t)m->n_volumes * FDEM_NAME_MAX);
  }
  free(flags);
  scratch_free(&b);
  if (st != FDEM_OK) fdem_model_free(out);
  return st;
}

void fdem_model_free(fdem_model *m)
{
  if (!m) return;
  free(m->x0);
  free(m->y0);
  free(m->z0);
  free(m->node_origin);
  free(m->node_block_start);
  free(m->tet);
  free(m->tet_origin);
  free(m->tet_volume);
  free(m->tet_breakable);
  free(m->cracks);
  free(m->surface_names);
  free(m->surface_offset);
  free(m->faces);
  free(m->boundary);
  free(m->volume_names);
  memset(m, 0, sizeof *m);
}
