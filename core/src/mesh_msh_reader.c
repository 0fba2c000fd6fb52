/* Reader for Gmsh's MSH 4.1 format, ASCII and binary.
 *
 * Reads the sections fdem needs ($MeshFormat, $PhysicalNames, $Entities,
 * $Nodes, $Elements) and skips the others. Every count is checked against
 * the bytes that remain before anything is allocated, so a truncated or
 * hostile file fails with a message naming the line (ASCII) or byte offset
 * (binary), never with a crash or a huge allocation.
 */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdem/mesh.h"
#include "scene_internal.h"

typedef struct {
  const char *path;
  const char *buf;
  size_t len, pos;
  int binary;
  int line; /* 1-based, maintained in ASCII mode */
  fdem_error *err;
  int failed;
} cursor;

static void where(const cursor *c, char *out, size_t n)
{
  if (c->binary) snprintf(out, n, "%s: byte offset %zu", c->path, c->pos);
  else snprintf(out, n, "%s:%d", c->path, c->line);
}

__attribute__((format(printf, 2, 3))) static void bad(cursor *c, const char *fmt, ...)
{
  if (c->failed) return;
  c->failed = 1;
  char loc[1100], msg[512];
  where(c, loc, sizeof loc);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  fdem_fail(c->err, FDEM_ERR_MESH_FILE, "%s: %s", loc, msg);
}

static void skip_space(cursor *c)
{
  while (c->pos < c->len) {
    char ch = c->buf[c->pos];
    if (ch == '\n') c->line++;
    else if (ch != ' ' && ch != '\t' && ch != '\r') break;
    c->pos++;
  }
}

/* Next whitespace-delimited token (ASCII), copied into tok. */
static int token(cursor *c, char *tok, size_t n)
{
  skip_space(c);
  size_t k = 0;
  while (c->pos < c->len && k + 1 < n) {
    char ch = c->buf[c->pos];
    if (ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n') break;
    tok[k++] = ch;
    c->pos++;
  }
  tok[k] = '\0';
  if (k == 0) bad(c, "unexpected end of file");
  return k > 0;
}

static int read_raw(cursor *c, void *dst, size_t n)
{
  if (c->failed) return 0;
  if (c->len - c->pos < n) {
    bad(c, "unexpected end of file (need %zu more bytes)", n);
    return 0;
  }
  memcpy(dst, c->buf + c->pos, n);
  c->pos += n;
  return 1;
}

static uint64_t rd_size(cursor *c)
{
  if (c->failed) return 0;
  if (c->binary) {
    uint64_t v = 0;
    read_raw(c, &v, sizeof v);
    return v;
  }
  char tok[64], *end;
  if (!token(c, tok, sizeof tok)) return 0;
  if (tok[0] == '-') {
    bad(c, "expected a non-negative integer, got \"%s\"", tok);
    return 0;
  }
  unsigned long long v = strtoull(tok, &end, 10);
  if (*end) bad(c, "expected an integer, got \"%s\"", tok);
  return v;
}

static int rd_int(cursor *c)
{
  if (c->failed) return 0;
  if (c->binary) {
    int32_t v = 0;
    read_raw(c, &v, sizeof v);
    return v;
  }
  char tok[64], *end;
  if (!token(c, tok, sizeof tok)) return 0;
  long v = strtol(tok, &end, 10);
  if (*end || v < INT32_MIN || v > INT32_MAX) bad(c, "expected an integer, got \"%s\"", tok);
  return (int)v;
}

static double rd_double(cursor *c)
{
  if (c->failed) return 0;
  if (c->binary) {
    double v = 0;
    read_raw(c, &v, sizeof v);
    return v;
  }
  char tok[64], *end;
  if (!token(c, tok, sizeof tok)) return 0;
  double v = strtod(tok, &end);
  if (*end) bad(c, "expected a number, got \"%s\"", tok);
  return v;
}

/* A node coordinate: a number, and a finite one. */
static double rd_coordinate(cursor *c, uint64_t tag)
{
  double v = rd_double(c);
  if (!c->failed && !isfinite(v)) bad(c, "node %" PRIu64 ": coordinate %g is not a finite number", tag, v);
  return v;
}

/* Reads a "$Name" line in either mode (section markers are always text). */
static int section_name(cursor *c, char *name, size_t n)
{
  skip_space(c);
  if (c->pos >= c->len) return 0;
  if (c->buf[c->pos] != '$') {
    bad(c, "expected a section marker ($...), got '%c'", c->buf[c->pos]);
    return 0;
  }
  int saved = c->binary;
  c->binary = 0;
  int ok = token(c, name, n);
  c->binary = saved;
  /* Binary data starts right after the marker's line break. */
  if (c->pos < c->len && c->buf[c->pos] == '\r') c->pos++;
  if (c->pos < c->len && c->buf[c->pos] == '\n') {
    c->pos++;
    c->line++;
  }
  return ok;
}

static void expect_end(cursor *c, const char *section)
{
  if (c->failed) return;
  char tok[80], want[80];
  snprintf(want, sizeof want, "$End%s", section);
  int saved = c->binary;
  c->binary = 0;
  int ok = token(c, tok, sizeof tok);
  c->binary = saved;
  if (ok && strcmp(tok, want)) bad(c, "expected %s, got \"%.40s\" (counts in the section do not match its data?)", want, tok);
}

static void skip_section(cursor *c, const char *name)
{
  char want[96];
  snprintf(want, sizeof want, "\n$End%s", name + 1);
  const char *hit = NULL;
  for (size_t p = c->pos; p + strlen(want) <= c->len; p++)
    if (c->buf[p] == '\n' && !memcmp(c->buf + p, want, strlen(want))) {
      hit = c->buf + p;
      break;
    }
  if (!hit) {
    bad(c, "section %s has no matching $End%s", name, name + 1);
    return;
  }
  for (const char *p = c->buf + c->pos; p < hit; p++)
    if (*p == '\n') c->line++;
  c->pos = (size_t)(hit - c->buf) + strlen(want);
}

/* A count read from the file must fit in what remains (each item takes at
 * least `min_bytes`), which bounds every allocation by the file size. */
static int plausible(cursor *c, uint64_t count, size_t min_bytes, const char *what)
{
  if (c->failed) return 0;
  if (count > (c->len - c->pos) / min_bytes + 1) {
    bad(c, "%s count %" PRIu64 " is larger than the file can hold", what, count);
    return 0;
  }
  return 1;
}

/* ---- sections -------------------------------------------------------------- */

typedef struct {
  int dim, tag;
  char name[FDEM_NAME_MAX];
} phys_name;

#define PHYS_PER_ENTITY 8

typedef struct {
  int dim, tag;
  int nphys;
  int phys[PHYS_PER_ENTITY];
} entity;

typedef struct {
  uint64_t tag;
  int64_t index;
} node_tag;

typedef struct {
  phys_name *names;
  int n_names;
  entity *ents;
  int64_t n_ents;
  node_tag *nodes; /* sorted by tag: tags may be sparse, so no table indexed by tag */
  int64_t n_node_tags;
} msh_state;

static void read_format(cursor *c)
{
  char tok[64];
  if (!token(c, tok, sizeof tok)) return;
  if (strcmp(tok, "4.1") != 0) {
    bad(c, "MSH version %s is not supported; export as version 4.1 (Gmsh: -format msh41)", tok);
    return;
  }
  int type = rd_int(c);
  int dsize = rd_int(c);
  if (c->failed) return;
  if (dsize != 8) {
    bad(c, "data size %d is not supported (need 8)", dsize);
    return;
  }
  if (type == 1) {
    /* Binary: after the newline, a raw int 1 tells the byte order. */
    while (c->pos < c->len && c->buf[c->pos] != '\n') c->pos++;
    if (c->pos >= c->len) {
      bad(c, "unexpected end of file after the binary header");
      return;
    }
    c->pos++;
    c->line++;
    int32_t one = 0;
    c->binary = 1;
    read_raw(c, &one, sizeof one);
    c->binary = 0;
    if (!c->failed && one != 1) bad(c, "binary file has the other byte order; not supported");
    c->binary = 1;
  } else if (type != 0) {
    bad(c, "file type %d is neither ASCII (0) nor binary (1)", type);
  }
  expect_end(c, "MeshFormat");
}

static void read_physical_names(cursor *c, msh_state *s)
{
  /* $PhysicalNames is text even in binary files. */
  int saved = c->binary;
  c->binary = 0;
  if (s->names) {
    bad(c, "second $PhysicalNames section");
    goto out;
  }
  uint64_t n = rd_size(c);
  if (!plausible(c, n, 6, "physical name")) goto out;
  s->names = calloc(n + 1, sizeof *s->names);
  if (!s->names) {
    bad(c, "out of memory");
    goto out;
  }
  for (uint64_t i = 0; i < n && !c->failed; i++) {
    phys_name *p = &s->names[s->n_names++];
    p->dim = rd_int(c);
    p->tag = rd_int(c);
    skip_space(c);
    if (c->pos >= c->len || c->buf[c->pos] != '"') {
      bad(c, "physical name must be in double quotes");
      break;
    }
    size_t start = ++c->pos;
    while (c->pos < c->len && c->buf[c->pos] != '"' && c->buf[c->pos] != '\n') c->pos++;
    if (c->pos >= c->len || c->buf[c->pos] != '"') {
      bad(c, "unterminated physical name");
      break;
    }
    size_t len = c->pos - start;
    if (len >= FDEM_NAME_MAX) {
      bad(c, "physical name longer than %d characters", FDEM_NAME_MAX - 1);
      break;
    }
    memcpy(p->name, c->buf + start, len);
    c->pos++;
  }
  expect_end(c, "PhysicalNames");
out:
  c->binary = saved;
}

static void read_entities(cursor *c, msh_state *s)
{
  if (s->ents) {
    bad(c, "second $Entities section");
    return;
  }
  uint64_t count[4], total = 0;
  for (int d = 0; d < 4; d++) {
    count[d] = rd_size(c);
    if (!plausible(c, count[d], 8, "entity")) return;
    total += count[d]; /* each at most the file's size: no wrap */
  }
  if (!plausible(c, total, 8, "entity")) return;
  s->ents = calloc(total + 1, sizeof *s->ents);
  if (!s->ents) {
    bad(c, "out of memory");
    return;
  }
  for (int d = 0; d < 4 && !c->failed; d++)
    for (uint64_t i = 0; i < count[d] && !c->failed; i++) {
      entity *e = &s->ents[s->n_ents++];
      e->dim = d;
      e->tag = rd_int(c);
      for (int k = 0; k < (d == 0 ? 3 : 6); k++) rd_double(c);
      uint64_t np = rd_size(c);
      if (!plausible(c, np, 1, "physical tag")) return;
      if (!c->failed && d >= 2 && np > PHYS_PER_ENTITY) { /* points' and curves' groups are not read */
        bad(c, "entity (dimension %d, tag %d) belongs to %" PRIu64 " physical groups; at most %d are read", d, e->tag,
            np, PHYS_PER_ENTITY);
        return;
      }
      for (uint64_t k = 0; k < np && !c->failed; k++) {
        int t = rd_int(c);
        if (!c->failed && (t == 0 || t == INT32_MIN)) bad(c, "physical tag %d is not a valid tag", t);
        if (c->failed) break;
        if (e->nphys < PHYS_PER_ENTITY) e->phys[e->nphys++] = t < 0 ? -t : t; /* the sign is an orientation */
      }
      if (d > 0) {
        uint64_t nb = rd_size(c);
        if (!plausible(c, nb, 1, "bounding entity")) return;
        for (uint64_t k = 0; k < nb; k++) rd_int(c);
      }
    }
  expect_end(c, "Entities");
}

static int cmp_node_tag(const void *a, const void *b)
{
  const node_tag *x = a, *y = b;
  return (x->tag > y->tag) - (x->tag < y->tag);
}

/* The mesh node of a file's node tag, -1 if the file has none such. */
static int64_t node_of_tag(const msh_state *s, uint64_t tag)
{
  int64_t lo = 0, hi = s->n_node_tags;
  while (lo < hi) {
    int64_t mid = lo + (hi - lo) / 2;
    if (s->nodes[mid].tag < tag) lo = mid + 1;
    else hi = mid;
  }
  return lo < s->n_node_tags && s->nodes[lo].tag == tag ? s->nodes[lo].index : -1;
}

static void read_nodes(cursor *c, msh_state *s, fdem_mesh *m)
{
  uint64_t blocks = rd_size(c), n = rd_size(c);
  rd_size(c); /* the tags' range: not needed, tags are looked up by value */
  rd_size(c);
  if (!plausible(c, n, c->binary ? 32 : 8, "node") || !plausible(c, blocks, c->binary ? 20 : 8, "node block")) return;
  s->nodes = malloc((n + 1) * sizeof *s->nodes);
  m->xyz = malloc((3 * n + 1) * sizeof *m->xyz);
  m->node_tag = malloc((n + 1) * sizeof *m->node_tag);
  if (!s->nodes || !m->xyz || !m->node_tag) {
    bad(c, "out of memory for %" PRIu64 " nodes", n);
    return;
  }
  uint64_t done = 0;
  for (uint64_t b = 0; b < blocks && !c->failed; b++) {
    int dim = rd_int(c);
    rd_int(c); /* entity tag */
    int parametric = rd_int(c);
    uint64_t nb = rd_size(c);
    if (c->failed) break;
    if (nb > n - done) {
      bad(c, "node blocks hold more nodes than the %" PRIu64 " announced", n);
      break;
    }
    for (uint64_t i = 0; i < nb && !c->failed; i++) {
      uint64_t t = rd_size(c);
      if (!c->failed && t == 0) bad(c, "node tag 0: tags start at 1");
      s->nodes[done + i] = (node_tag){t, (int64_t)(done + i)};
      m->node_tag[done + i] = (int64_t)t;
    }
    int extra = parametric ? dim : 0;
    for (uint64_t i = 0; i < nb && !c->failed; i++) {
      for (int k = 0; k < 3; k++) m->xyz[3 * (done + i) + k] = rd_coordinate(c, s->nodes[done + i].tag);
      for (int k = 0; k < extra; k++) rd_double(c);
    }
    done += nb;
  }
  m->n_nodes = (int64_t)done;
  s->n_node_tags = (int64_t)done;
  if (!c->failed && done != n) bad(c, "section announced %" PRIu64 " nodes but holds %" PRIu64, n, done);
  if (c->failed) return;
  qsort(s->nodes, (size_t)done, sizeof *s->nodes, cmp_node_tag);
  for (uint64_t i = 1; i < done; i++)
    if (s->nodes[i].tag == s->nodes[i - 1].tag) {
      bad(c, "node tag %" PRIu64 " appears twice in $Nodes", s->nodes[i].tag);
      return;
    }
  expect_end(c, "Nodes");
}

static int nodes_per_element(int type)
{
  switch (type) {
  case 15: return 1; /* point */
  case 1: return 2;  /* line */
  case 2: return 3;  /* triangle */
  case 3: return 4;  /* quadrangle */
  case 4: return 4;  /* tetrahedron */
  case 5: return 8;  /* hexahedron */
  case 6: return 6;  /* prism */
  case 7: return 5;  /* pyramid */
  case 8: return 3;  /* second-order line */
  case 9: return 6;  /* second-order triangle */
  case 11: return 10; /* second-order tetrahedron */
  default: return 0;
  }
}

/* The dimension of a supported element type (that of the block it must be in). */
static int dimension_of(int type)
{
  switch (type) {
  case 15: return 0;
  case 1: case 8: return 1;
  case 2: case 3: case 9: return 2;
  default: return 3;
  }
}

static const entity *find_entity(const msh_state *s, int dim, int tag)
{
  for (int64_t i = 0; i < s->n_ents; i++)
    if (s->ents[i].dim == dim && s->ents[i].tag == tag) return &s->ents[i];
  return NULL;
}

/* Index of the named group for physical tag `tag` of dimension `dim`,
 * created (with a generated name when unnamed) on first use. */
static int32_t group_index(const msh_state *s, fdem_mesh *m, int dim, int tag)
{
  const char *name = NULL;
  char gen[FDEM_NAME_MAX];
  for (int i = 0; i < s->n_names; i++)
    if (s->names[i].dim == dim && s->names[i].tag == tag) name = s->names[i].name;
  if (!name) {
    snprintf(gen, sizeof gen, "%s_%d", dim == 3 ? "volume" : "surface", tag);
    name = gen;
  }
  int *n = dim == 3 ? &m->n_volumes : &m->n_surfaces;
  char(**names)[FDEM_NAME_MAX] = dim == 3 ? &m->volume_names : &m->surface_names;
  for (int i = 0; i < *n; i++)
    if (!strcmp((*names)[i], name)) return i;
  char(*p)[FDEM_NAME_MAX] = realloc(*names, (size_t)(*n + 1) * FDEM_NAME_MAX);
  if (!p) return -2;
  *names = p;
  snprintf(p[*n], FDEM_NAME_MAX, "%s", name);
  return (*n)++;
}

static int grow(void **p, int64_t *cap, int64_t need, size_t elem)
{
  if (need <= *cap) return 0;
  int64_t c = *cap ? *cap : 1024;
  while (c < need) c *= 2;
  void *q = realloc(*p, (size_t)c * elem);
  if (!q) return -1;
  *p = q;
  *cap = c;
  return 0;
}

static void read_elements(cursor *c, msh_state *s, fdem_mesh *m)
{
  uint64_t blocks = rd_size(c), n = rd_size(c), done = 0;
  rd_size(c);
  rd_size(c);
  if (!plausible(c, n, c->binary ? 16 : 4, "element") || !plausible(c, blocks, c->binary ? 20 : 8, "element block"))
    return;
  int64_t tet_cap = 0, tri_cap = 0, tri_grp_cap = 0, tet_grp_cap = 0, tag_cap = 0;
  int64_t node[10];
  for (uint64_t b = 0; b < blocks && !c->failed; b++) {
    int dim = rd_int(c), etag = rd_int(c), type = rd_int(c);
    uint64_t nb = rd_size(c);
    if (c->failed) break;
    int per = nodes_per_element(type);
    if (per == 0) {
      bad(c, "element type %d is not supported", type);
      break;
    }
    if (type == 11 || type == 9) {
      bad(c, "second-order elements (type %d) are not supported; export a linear mesh", type);
      break;
    }
    if (dim == 3 && type != 4) {
      bad(c, "volume elements of type %d are not supported; fdem needs tetrahedra (type 4)", type);
      break;
    }
    if (dim != dimension_of(type)) {
      bad(c, "elements of type %d (dimension %d) in a block of dimension %d", type, dimension_of(type), dim);
      break;
    }
    if (nb > n - done) {
      bad(c, "element blocks hold more elements than the %" PRIu64 " announced", n);
      break;
    }
    done += nb;
    if (!plausible(c, nb, c->binary ? 8 * (size_t)(per + 1) : 2 * (size_t)(per + 1), "element")) break;
    const entity *e = find_entity(s, dim, etag);
    if (!e && (type == 4 || type == 2) && s->n_ents > 0) {
      bad(c, "element block refers to unknown entity (dim %d, tag %d)", dim, etag);
      break;
    }
    if (e && dim == 3 && e->nphys > 1) { /* a tet has one volume: its material, whether it may break */
      bad(c, "volume entity %d belongs to %d physical volumes; fdem gives each tetrahedron one: put each volume "
             "entity in one physical volume (several entities may share one)", etag, e->nphys);
      break;
    }
    int32_t groups[PHYS_PER_ENTITY];
    int ngroups = 0;
    for (int k = 0; e && dim >= 2 && k < e->nphys; k++) { /* points' and curves' groups name nothing fdem uses */
      groups[ngroups] = group_index(s, m, dim, e->phys[k]);
      if (groups[ngroups] == -2) {
        bad(c, "out of memory");
        return;
      }
      ngroups++;
    }
    for (uint64_t i = 0; i < nb && !c->failed; i++) {
      uint64_t element_tag = rd_size(c);
      for (int k = 0; k < per; k++) {
        uint64_t t = rd_size(c);
        int64_t id = node_of_tag(s, t);
        if (!c->failed && id < 0)
          bad(c, "element %" PRIu64 " refers to node tag %" PRIu64 ", which is not in $Nodes", element_tag, t);
        node[k] = id;
      }
      if (c->failed) break;
      if (type == 4) {
        if (grow((void **)&m->tets, &tet_cap, 4 * (m->n_tets + 1), sizeof *m->tets) ||
            grow((void **)&m->tet_volume, &tet_grp_cap, m->n_tets + 1, sizeof *m->tet_volume) ||
            grow((void **)&m->tet_tag, &tag_cap, m->n_tets + 1, sizeof *m->tet_tag)) {
          bad(c, "out of memory");
          return;
        }
        memcpy(m->tets + 4 * m->n_tets, node, 4 * sizeof *node);
        m->tet_tag[m->n_tets] = (int64_t)element_tag;
        m->tet_volume[m->n_tets++] = ngroups ? groups[0] : -1;
      } else if (type == 2) {
        for (int g = 0; g < ngroups; g++) {
          if (grow((void **)&m->tris, &tri_cap, 3 * (m->n_tris + 1), sizeof *m->tris) ||
              grow((void **)&m->tri_surface, &tri_grp_cap, m->n_tris + 1, sizeof *m->tri_surface)) {
            bad(c, "out of memory");
            return;
          }
          memcpy(m->tris + 3 * m->n_tris, node, 3 * sizeof *node);
          m->tri_surface[m->n_tris++] = groups[g];
        }
      }
    }
  }
  if (!c->failed && done != n) bad(c, "section announced %" PRIu64 " elements but holds %" PRIu64, n, done);
  expect_end(c, "Elements");
}

fdem_status fdem_mesh_read_msh(const char *path, fdem_mesh *m, fdem_error *err)
{
  memset(m, 0, sizeof *m);
  char *text = NULL;
  size_t len = 0;
  fdem_diagnostics d = {0};
  if (scene_read_file(path, (size_t)1 << 32, &text, &len, &d) != 0) {
    fdem_status st = fdem_fail(err, FDEM_ERR_IO, "%s: %s", path, d.count ? d.items[0].message : "cannot read");
    fdem_diagnostics_free(&d);
    return st;
  }
  cursor c = {.path = path, .buf = text, .len = len, .line = 1, .err = err};
  msh_state s = {0};
  int have_format = 0, have_nodes = 0, have_elements = 0;
  char name[80];
  while (!c.failed && section_name(&c, name, sizeof name)) {
    if (!strcmp(name, "$MeshFormat")) {
      read_format(&c);
      have_format = 1;
    } else if (!have_format) {
      bad(&c, "file must start with $MeshFormat (is this a Gmsh .msh file?)");
    } else if (!strcmp(name, "$PhysicalNames")) {
      if (have_elements) bad(&c, "$PhysicalNames after $Elements: the elements' groups would lose their names");
      read_physical_names(&c, &s);
    } else if (!strcmp(name, "$Entities")) {
      if (have_elements) bad(&c, "$Entities after $Elements: the elements' physical groups would be lost");
      read_entities(&c, &s);
    } else if (!strcmp(name, "$Nodes")) {
      if (have_nodes) bad(&c, "second $Nodes section");
      read_nodes(&c, &s, m);
      have_nodes = 1;
    } else if (!strcmp(name, "$Elements")) {
      if (!have_nodes) bad(&c, "$Elements before $Nodes");
      if (have_elements) bad(&c, "second $Elements section");
      read_elements(&c, &s, m);
      have_elements = 1;
    } else {
      skip_section(&c, name);
    }
  }
  if (!c.failed && !have_format) bad(&c, "not a Gmsh .msh file (no $MeshFormat)");
  if (!c.failed && (!have_nodes || !have_elements)) bad(&c, "file has no %s section", have_nodes ? "$Elements" : "$Nodes");
  if (!c.failed && m->n_tets == 0) bad(&c, "the mesh has no tetrahedra (element type 4)");
  free(s.names);
  free(s.ents);
  free(s.nodes);
  free(text);
  if (c.failed) {
    fdem_mesh_free(m);
    return FDEM_ERR_MESH_FILE;
  }
  return FDEM_OK;
}
