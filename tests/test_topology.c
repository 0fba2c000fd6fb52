/* FDEM topology invariants for all-, none- and partly-breakable meshes. */
#include "fdem/mesh.h"
#include "test_scenes.h"
#include "test_util.h"

typedef struct { int64_t v[3]; } tri_key;

static int cmp_i64(const void *a, const void *b)
{
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

static int cmp_tri(const void *a, const void *b)
{
  const tri_key *x = a, *y = b;
  for (int k = 0; k < 3; k++)
    if (x->v[k] != y->v[k]) return x->v[k] < y->v[k] ? -1 : 1;
  return 0;
}

static void sort3(int64_t *v) { qsort(v, 3, sizeof *v, cmp_i64); }

/* Faces of the model's tets that two tets share by node ids (glued faces). */
static int64_t glued_faces(const fdem_model *m)
{
  int64_t nf = 4 * m->n_tets, glued = 0;
  tri_key *f = malloc((size_t)nf * sizeof *f);
  for (int64_t t = 0; t < m->n_tets; t++)
    for (int l = 0; l < 4; l++) {
      for (int k = 0; k < 3; k++) f[4 * t + l].v[k] = m->tet[4 * t + fdem_tet_face_corners[l][k]];
      sort3(f[4 * t + l].v);
    }
  qsort(f, (size_t)nf, sizeof *f, cmp_tri);
  for (int64_t i = 0; i + 1 < nf; i++)
    if (!cmp_tri(&f[i], &f[i + 1])) glued++, i++;
  free(f);
  return glued;
}

/* Unique edges of the input mesh, for the Euler characteristic. */
static int64_t mesh_edges(const fdem_mesh *m)
{
  int64_t ne = 6 * m->n_tets, n = 0;
  int64_t *e = malloc((size_t)ne * 2 * sizeof *e);
  for (int64_t t = 0; t < m->n_tets; t++)
    for (int a = 0; a < 4; a++)
      for (int b = a + 1; b < 4; b++) {
        int64_t x = m->tets[4 * t + a], y = m->tets[4 * t + b];
        e[2 * n] = x < y ? x : y;
        e[2 * n + 1] = x < y ? y : x;
        n++;
      }
  int64_t *key = malloc((size_t)ne * sizeof *key);
  for (int64_t i = 0; i < ne; i++) key[i] = e[2 * i] * (m->n_nodes + 1) + e[2 * i + 1];
  qsort(key, (size_t)ne, sizeof *key, cmp_i64);
  int64_t u = ne ? 1 : 0;
  for (int64_t i = 1; i < ne; i++) u += key[i] != key[i - 1];
  free(e);
  free(key);
  return u;
}

static void node(const fdem_model *m, int64_t n, double p[3]) { p[0] = m->x0[n], p[1] = m->y0[n], p[2] = m->z0[n]; }

static void area_vector(const fdem_model *m, const int64_t nd[3], double a[3], double c[3])
{
  double p[3][3];
  for (int k = 0; k < 3; k++) node(m, nd[k], p[k]);
  double u[3], v[3];
  for (int k = 0; k < 3; k++) u[k] = p[1][k] - p[0][k], v[k] = p[2][k] - p[0][k], c[k] = (p[0][k] + p[1][k] + p[2][k]) / 3;
  a[0] = 0.5 * (u[1] * v[2] - u[2] * v[1]);
  a[1] = 0.5 * (u[2] * v[0] - u[0] * v[2]);
  a[2] = 0.5 * (u[0] * v[1] - u[1] * v[0]);
}

static void tet_centroid(const fdem_model *m, int64_t t, double c[3])
{
  c[0] = c[1] = c[2] = 0;
  for (int k = 0; k < 4; k++) {
    double p[3];
    node(m, m->tet[4 * t + k], p);
    for (int d = 0; d < 3; d++) c[d] += p[d] / 4;
  }
}

static void check_case(const char *shape, const char *breakable, int chi, const char *label)
{
  fdem_scene s;
  fdem_mesh mesh;
  fdem_model m;
  fdem_error err = {0};
  CHECK(test_scene_cavity(&s, shape, 0.02, 0.04, breakable, "") == FDEM_OK, "%s: scene", label);
  CHECK(fdem_mesh_generate(&s, &mesh, &err) == FDEM_OK, "%s: mesh: %s", label, err.message);
  CHECK(fdem_model_build(&mesh, &s, &m, &err) == FDEM_OK, "%s: topology: %s", label, err.message);
  fdem_mesh_stats st;
  fdem_model_stats(&m, &mesh, &st);

  int64_t T = m.n_tets, B = m.n_boundary_faces, internal = (4 * T - B) / 2;
  CHECK((4 * T - B) % 2 == 0, "%s: 4T - B is odd", label);
  /* Euler characteristic of the meshed solid: 1 for a ball, 2 for a ball with a cavity. */
  int64_t V = mesh.n_nodes, E = mesh_edges(&mesh), F = internal + B;
  CHECK(V - E + F - T == chi, "%s: V - E + F - T = %lld, want %d", label, (long long)(V - E + F - T), chi);
  /* Every internal face is either glued or carries exactly one crack element. */
  int64_t nbrk = 0;
  for (int64_t t = 0; t < T; t++) nbrk += m.tet_breakable[t];
  CHECK(glued_faces(&m) + m.n_cracks == internal, "%s: glued %lld + cracks %lld != internal faces %lld", label,
        (long long)glued_faces(&m), (long long)m.n_cracks, (long long)internal);
  if (nbrk == T) {
    CHECK(m.n_nodes == 4 * T, "%s: all breakable: nodes %lld, want 4 x %lld", label, (long long)m.n_nodes, (long long)T);
    CHECK(m.n_cracks == internal, "%s: all breakable: every internal face cracked", label);
  } else if (nbrk == 0) {
    CHECK(m.n_nodes == mesh.n_nodes, "%s: none breakable: nodes %lld, want %lld", label, (long long)m.n_nodes,
          (long long)mesh.n_nodes);
    CHECK(m.n_cracks == 0, "%s: none breakable: no cracks", label);
  } else {
    CHECK(m.n_nodes > mesh.n_nodes && m.n_nodes < 4 * T, "%s: mixed: nodes %lld between %lld and %lld", label,
          (long long)m.n_nodes, (long long)mesh.n_nodes, (long long)(4 * T));
  }

  /* Crack elements: both sides breakable, nodes paired at one point, the
   * normal (outward from tet[0]) pointing into tet[1]. */
  int bad_pair = 0, bad_side = 0, bad_normal = 0, pinned = 0, fully_pinned = 0;
  for (int64_t i = 0; i < m.n_cracks; i++) {
    const fdem_crack_element *c = &m.cracks[i];
    bad_side += !(m.tet_breakable[c->tet[0]] && m.tet_breakable[c->tet[1]]);
    for (int k = 0; k < 3; k++) {
      double a[3], b[3];
      node(&m, c->node[0][k], a);
      node(&m, c->node[1][k], b);
      bad_pair += a[0] != b[0] || a[1] != b[1] || a[2] != b[2];
      pinned += c->node[0][k] == c->node[1][k];
    }
    fully_pinned += c->node[0][0] == c->node[1][0] && c->node[0][1] == c->node[1][1] && c->node[0][2] == c->node[1][2];
    double av[3], fc[3], c0[3], c1[3];
    area_vector(&m, c->node[0], av, fc);
    tet_centroid(&m, c->tet[0], c0);
    tet_centroid(&m, c->tet[1], c1);
    bad_normal += av[0] * (c1[0] - c0[0]) + av[1] * (c1[1] - c0[1]) + av[2] * (c1[2] - c0[2]) <= 0;
  }
  CHECK(bad_side == 0 && bad_pair == 0 && bad_normal == 0, "%s: crack elements: %d one-sided, %d unpaired, %d flipped",
        label, bad_side, bad_pair, bad_normal);
  /* Pinned vertices (both sides one node) occur only at the edge of a partly
   * breakable region, and never all three. */
  CHECK(fully_pinned == 0, "%s: %d crack elements that can never open", label, fully_pinned);
  CHECK(nbrk == T ? pinned == 0 : 1, "%s: %d pinned crack vertices in an all-breakable mesh", label, pinned);

  /* Boundary faces point outward: the divergence theorem over outer + cavity
   * surfaces gives the volume; a box face's area vector is its outward area. */
  double vol = 0, xmin[3] = {0, 0, 0};
  int outward = 1;
  const char *closed[2] = {"outer", "cavity"};
  for (int g = 0; g < 2; g++) {
    int sid = fdem_model_find_surface(&m, closed[g]);
    CHECK(sid >= 0, "%s: surface %s", label, closed[g]);
    for (int64_t f = sid < 0 ? 0 : m.surface_offset[sid]; sid >= 0 && f < m.surface_offset[sid + 1]; f++) {
      double av[3], fc[3], tc[3];
      area_vector(&m, m.faces[f].node, av, fc);
      tet_centroid(&m, m.faces[f].tet, tc);
      if (av[0] * (fc[0] - tc[0]) + av[1] * (fc[1] - tc[1]) + av[2] * (fc[2] - tc[2]) <= 0) outward = 0;
      vol += (fc[0] * av[0] + fc[1] * av[1] + fc[2] * av[2]) / 3;
    }
  }
  int sx = fdem_model_find_surface(&m, "box_xmin");
  for (int64_t f = m.surface_offset[sx]; f < m.surface_offset[sx + 1]; f++) {
    double av[3], fc[3];
    area_vector(&m, m.faces[f].node, av, fc);
    for (int k = 0; k < 3; k++) xmin[k] += av[k];
  }
  CHECK(outward, "%s: every named boundary face points out of its tet", label);
  CHECK_REL(vol, st.volume, 1e-10, "divergence-theorem volume");
  CHECK_REL(xmin[0], -0.04, 1e-10, "box_xmin area vector x");
  CHECK(fabs(xmin[1]) < 1e-12 && fabs(xmin[2]) < 1e-12, "%s: box_xmin is flat", label);
  CHECK(st.min_dihedral_deg > 5 && st.min_dihedral_deg < 70.53, "%s: min dihedral %.3g", label, st.min_dihedral_deg);

  fdem_model_free(&m);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&s);
}

int main(void)
{
  check_case("sphere", "{\"type\": \"none\"}", 2, "sphere/none");
  check_case("sphere", "{\"type\": \"all\"}", 2, "sphere/all");
  check_case("cylinder", "{\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.03}", 2, "cylinder/distance");
  check_case("cylinder", "{\"type\": \"volumes\", \"volumes\": [\"rock\"]}", 2, "cylinder/volumes");

  /* A broken mesh: a face shared by three tets, a zero-volume tet. */
  fdem_scene s;
  test_scene_cavity(&s, "sphere", 0.02, 0.04, "{\"type\": \"none\"}", "");
  double xyz[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1, 1};
  int64_t tets[] = {0, 1, 2, 3, 0, 2, 1, 4, 0, 1, 2, 5};
  fdem_mesh bad = {.n_nodes = 6, .xyz = xyz, .n_tets = 3, .tets = tets};
  fdem_model m;
  fdem_error err = {0};
  CHECK(fdem_model_build(&bad, &s, &m, &err) == FDEM_ERR_TOPOLOGY && strstr(err.message, "more than two"),
        "non-manifold face: %s", err.message);
  double flat[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  int64_t one[] = {0, 1, 2, 3};
  fdem_mesh zero = {.n_nodes = 4, .xyz = flat, .n_tets = 1, .tets = one};
  fdem_error_clear(&err);
  CHECK(fdem_model_build(&zero, &s, &m, &err) == FDEM_ERR_TOPOLOGY && strstr(err.message, "zero volume"),
        "zero-volume tet: %s", err.message);
  fdem_scene_free(&s);
  return test_finish("test_topology");
}
