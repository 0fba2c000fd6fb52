/* .msh 4.1 import: files that Gmsh writes (ASCII and binary) read back to the
 * mesh Gmsh made; broken files fail with the line or byte offset at fault. */
#include "fdem/mesh.h"
#include "test_scenes.h"
#include "test_util.h"

static double mesh_volume(const fdem_mesh *m)
{
  double v = 0;
  for (int64_t t = 0; t < m->n_tets; t++) {
    const double *a = &m->xyz[3 * m->tets[4 * t]], *b = &m->xyz[3 * m->tets[4 * t + 1]];
    const double *c = &m->xyz[3 * m->tets[4 * t + 2]], *d = &m->xyz[3 * m->tets[4 * t + 3]];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, p[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]},
           w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    v += fabs(u[0] * (p[1] * w[2] - p[2] * w[1]) - u[1] * (p[0] * w[2] - p[2] * w[0]) + u[2] * (p[0] * w[1] - p[1] * w[0])) / 6;
  }
  return v;
}

static int64_t group_tris(const fdem_mesh *m, const char *name)
{
  int g = fdem_mesh_find_surface(m, name);
  int64_t n = 0;
  for (int64_t i = 0; g >= 0 && i < m->n_tris; i++) n += m->tri_surface[i] == g;
  return n;
}

static void compare(const fdem_mesh *ref, const fdem_mesh *got, const char *what)
{
  CHECK(got->n_nodes == ref->n_nodes, "%s: nodes %lld vs %lld", what, (long long)got->n_nodes, (long long)ref->n_nodes);
  CHECK(got->n_tets == ref->n_tets, "%s: tets %lld vs %lld", what, (long long)got->n_tets, (long long)ref->n_tets);
  CHECK(got->n_surfaces == ref->n_surfaces, "%s: surfaces %d vs %d", what, got->n_surfaces, ref->n_surfaces);
  CHECK(got->n_volumes == 1 && !strcmp(got->volume_names[0], "rock"), "%s: volume group", what);
  const char *names[] = {"box_xmin", "box_zmax", "outer", "cavity_wall", "cavity"};
  for (int i = 0; i < 5; i++)
    CHECK(group_tris(got, names[i]) == group_tris(ref, names[i]) && group_tris(ref, names[i]) > 0,
          "%s: triangles of %s: %lld vs %lld", what, names[i], (long long)group_tris(got, names[i]),
          (long long)group_tris(ref, names[i]));
  /* Coordinates are printed with 16 digits in ASCII: the volume agrees to round-off. */
  CHECK_REL(mesh_volume(got), mesh_volume(ref), 1e-12, "mesh volume");
  for (int64_t t = 0; t < got->n_tets; t++)
    if (got->tet_volume[t] != 0) {
      CHECK(0, "%s: tet %lld not in volume 'rock'", what, (long long)t);
      break;
    }
}

static void write_text(const char *path, const char *text, size_t n)
{
  FILE *f = fopen(path, "wb");
  fwrite(text, 1, n, f);
  fclose(f);
}

static char *read_all(const char *path, size_t *n)
{
  FILE *f = fopen(path, "rb");
  fseek(f, 0, SEEK_END);
  *n = (size_t)ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = malloc(*n + 1);
  *n = fread(s, 1, *n, f);
  s[*n] = 0;
  fclose(f);
  return s;
}

/* Reads a broken variant and checks the error names the place. */
static void expect_failure(const char *path, const char *text, size_t n, const char *says)
{
  write_text(path, text, n);
  fdem_mesh m;
  fdem_error err = {0};
  fdem_status st = fdem_mesh_read_msh(path, &m, &err);
  CHECK(st == FDEM_ERR_MESH_FILE, "%s: accepted (status %d)", says, st);
  CHECK(strstr(err.message, says) != NULL, "message '%s' lacks '%s'", err.message, says);
}

static char *replace_once(const char *s, const char *from, const char *to)
{
  const char *at = strstr(s, from);
  if (!at) return NULL;
  size_t n = strlen(s) - strlen(from) + strlen(to);
  char *r = malloc(n + 1);
  size_t k = (size_t)(at - s);
  memcpy(r, s, k);
  strcpy(r + k, to);
  strcat(r, at + strlen(from));
  return r;
}

int main(void)
{
  fdem_scene s;
  CHECK(test_scene_cavity(&s, "sphere", 0.02, 0.05, "{\"type\": \"none\"}", "") == FDEM_OK, "scene");
  fdem_mesh ref, got;
  fdem_error err = {0};
  CHECK(fdem_mesh_generate(&s, &ref, &err) == FDEM_OK, "generate: %s", err.message);

  const char *ascii = "import_ascii.msh", *binary = "import_binary.msh";
  CHECK(fdem_mesh_export_msh(&s, ascii, 0, &err) == FDEM_OK, "export ascii: %s", err.message);
  CHECK(fdem_mesh_export_msh(&s, binary, 1, &err) == FDEM_OK, "export binary: %s", err.message);
  for (int b = 0; b < 2; b++) {
    const char *path = b ? binary : ascii;
    fdem_error e = {0};
    fdem_status st = fdem_mesh_read_msh(path, &got, &e);
    CHECK(st == FDEM_OK, "%s: %s", path, e.message);
    if (st == FDEM_OK) {
      compare(&ref, &got, path);
      fdem_mesh_free(&got);
    }
  }

  /* Broken ASCII files. */
  size_t n;
  char *text = read_all(ascii, &n);
  expect_failure("bad.msh", text, n / 2, "bad.msh:");
  char *v = replace_once(text, "4.1 0 8", "2.2 0 8");
  expect_failure("bad.msh", v, strlen(v), "version 2.2 is not supported");
  free(v);
  v = replace_once(text, "$EndNodes", "$EndNode");
  expect_failure("bad.msh", v, strlen(v), "expected $EndNodes");
  free(v);
  expect_failure("bad.msh", "hello world\n", 12, "section marker");
  expect_failure("bad.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 99999999999 1 2\n", 60,
                 "larger than the file can hold");
  /* An element that names a node the file does not have: find the first tet
   * block ("3 <tag> 4 <n>") and corrupt its first node tag. */
  const char *el = strstr(text, "$Elements");
  const char *blk = el ? strstr(el, "\n3 ") : NULL;
  if (blk) {
    const char *line2 = strchr(blk + 1, '\n') + 1; /* "elemTag n1 n2 n3 n4" */
    const char *sp = strchr(line2, ' ') + 1;
    size_t k = (size_t)(sp - text);
    char *bad = malloc(n + 16);
    memcpy(bad, text, k);
    strcpy(bad + k, "987654321");
    strcat(bad, strchr(sp, ' '));
    expect_failure("bad.msh", bad, strlen(bad), "node tag 987654321");
    int line = 1;
    for (size_t i = 0; i < k; i++) line += text[i] == '\n';
    char want[64];
    snprintf(want, sizeof want, "bad.msh:%d:", line);
    expect_failure("bad.msh", bad, strlen(bad), want);
    free(bad);
  }
  free(text);

  /* Broken binary files report byte offsets. */
  text = read_all(binary, &n);
  expect_failure("bad.msh", text, n * 2 / 3, "byte offset");
  free(text);

  fdem_error e = {0};
  CHECK(fdem_mesh_read_msh("does/not/exist.msh", &got, &e) == FDEM_ERR_IO, "missing file");

  fdem_mesh_free(&ref);
  fdem_scene_free(&s);
  return test_finish("test_mesh_import");
}
