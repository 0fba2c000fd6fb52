/* The domain decomposition (fdem/partition.h): every tet owned once, the
 * copies of a mesh node on one rank, METIS's balance and edge cut, and each
 * rank's ghost elements and ghost nodes, counted here a second way (a
 * stamp per rank instead of the library's sorted pairs). */
#include "fdem/partition.h"
#include "sim_internal.h" /* SUM_BLOCK, SUM_BLOCK_NODES */
#include "test_scenes.h"
#include "test_util.h"

typedef struct {
  int64_t v[3];
  int64_t tet;
} face_key;

static int cmp_face(const void *a, const void *b)
{
  const face_key *x = a, *y = b;
  for (int k = 0; k < 3; k++)
    if (x->v[k] != y->v[k]) return x->v[k] < y->v[k] ? -1 : 1;
  return 0;
}

static int cmp_i64(const void *a, const void *b)
{
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

/* Tet pairs across a face with different owners: glued faces (shared model
 * nodes) and crack elements. */
static int64_t edge_cut(const fdem_model *m, const int32_t *part)
{
  int64_t nf = 4 * m->n_tets, cut = 0;
  face_key *f = malloc((size_t)nf * sizeof *f);
  for (int64_t i = 0; i < nf; i++) {
    for (int k = 0; k < 3; k++) f[i].v[k] = m->tet[4 * (i / 4) + fdem_tet_face_corners[i % 4][k]];
    qsort(f[i].v, 3, sizeof(int64_t), cmp_i64);
    f[i].tet = i / 4;
  }
  qsort(f, (size_t)nf, sizeof *f, cmp_face);
  for (int64_t i = 0; i + 1 < nf; i++)
    if (!cmp_face(&f[i], &f[i + 1])) cut += part[f[i].tet] != part[f[i + 1].tet], i++;
  for (int64_t c = 0; c < m->n_cracks; c++) cut += part[m->cracks[c].tet[0]] != part[m->cracks[c].tet[1]];
  free(f);
  return cut;
}

/* block: the rank that sums the element's block (the block method), or -1. */
static int element_is_local(const int64_t *nodes, int count, const int32_t *node_part, int32_t block, int r)
{
  if (block == r) return 1;
  for (int k = 0; k < count; k++)
    if (node_part[nodes[k]] == r) return 1;
  return 0;
}

/* Stamps the ghost nodes of an element local on r, counting each new one
 * as sent by its owner; returns how many were new. */
static int64_t stamp_ghosts(const int64_t *nodes, int count, const int32_t *node_part, int r, int32_t *stamp,
                            int64_t *sent)
{
  int64_t added = 0;
  for (int k = 0; k < count; k++)
    if (node_part[nodes[k]] != r && stamp[nodes[k]] != r) stamp[nodes[k]] = r, added++, sent[node_part[nodes[k]]]++;
  return added;
}

/* The block method's promise: every sum block (SUM_BLOCK tets or crack
 * elements, SUM_BLOCK_NODES nodes) owned whole, the tet blocks in contiguous runs in rank order,
 * and each node and crack block with the rank that has most of its elements. */
static void check_blocks(const fdem_model *m, const fdem_partition *p, const char *label)
{
  const int B = SUM_BLOCK, BN = SUM_BLOCK_NODES;
  int whole = 1, ordered = 1, majority = 1;
  for (int64_t t = 0; t < m->n_tets; t++) {
    whole &= p->tet_part[t] == p->tet_part[t / B * B];
    ordered &= t == 0 || p->tet_part[t] >= p->tet_part[t - 1] || p->method == FDEM_PARTITION_METIS_BLOCKS; /* placed by METIS */
  }
  int64_t *count = calloc((size_t)p->parts, sizeof *count);
  for (int64_t b = 0; b * BN < m->n_nodes; b++) {
    memset(count, 0, (size_t)p->parts * sizeof *count);
    for (int64_t i = 0; i < 4 * m->n_tets; i++)
      if (m->tet[i] / BN == b) count[p->tet_part[i / 4]]++;
    for (int64_t n = b * BN; n < m->n_nodes && n < (b + 1) * BN; n++) {
      whole &= p->node_part[n] == p->node_part[b * BN];
      for (int r = 0; r < p->parts; r++) majority &= count[r] < count[p->node_part[n]] || (count[r] == count[p->node_part[n]] && r >= p->node_part[n]);
    }
  }
  for (int64_t b = 0; b * B < m->n_cracks; b++) {
    memset(count, 0, (size_t)p->parts * sizeof *count);
    for (int64_t c = b * B; c < m->n_cracks && c < (b + 1) * B; c++) count[p->tet_part[m->cracks[c].tet[0]]]++;
    for (int64_t c = b * B; c < m->n_cracks && c < (b + 1) * B; c++) {
      whole &= p->crack_part[c] == p->crack_part[b * B];
      for (int r = 0; r < p->parts; r++) majority &= count[r] < count[p->crack_part[c]] || (count[r] == count[p->crack_part[c]] && r >= p->crack_part[c]);
    }
  }
  CHECK(whole && ordered && majority, "%s, %d parts: blocks whole %d, tet blocks in rank order %d, owners by majority %d",
        label, p->parts, whole, ordered, majority);
  free(count);
}

static void check_partition(const fdem_model *m, int parts, int adaptive, fdem_partition_method method, const char *label)
{
  fdem_partition p, q;
  fdem_error err = {0};
  const int blocks = method == FDEM_PARTITION_BLOCKS || method == FDEM_PARTITION_METIS_BLOCKS; /* whole blocks */
  CHECK(fdem_partition_build_method(m, parts, adaptive, method, &p, &err) == FDEM_OK, "%s, %d parts: %s", label, parts,
        err.message);
  if (!p.part) return;
  if (blocks) check_blocks(m, &p, label);

  int64_t *owned = calloc((size_t)parts, sizeof *owned), *weight = calloc((size_t)parts, sizeof *weight);
  int bad_tet = 0;
  for (int64_t t = 0; t < m->n_tets; t++) {
    int32_t r = p.tet_part[t];
    if (r < 0 || r >= parts) bad_tet = 1;
    else owned[r]++, weight[r] += p.tet_weight[t];
  }
  CHECK(!bad_tet, "%s, %d parts: a tet's owner is out of range", label, parts);
  int64_t total_weight = 0, most_weight = 0;
  for (int r = 0; r < parts; r++) {
    CHECK(owned[r] > 0 && owned[r] == p.part[r].owned_tets, "%s, %d parts: rank %d owns %lld tets, reported %lld",
          label, parts, r, (long long)owned[r], (long long)p.part[r].owned_tets);
    total_weight += weight[r], most_weight = weight[r] > most_weight ? weight[r] : most_weight;
  }
  /* METIS's default tolerance is 3% over the mean; one tet's weight on top of it. Blocks: a run
   * ends at the block whose middle passes its share, so it holds at most one block over it. */
  double mean = (double)total_weight / parts, slack = 200;
  if (blocks)
    for (int64_t b = 0; b * SUM_BLOCK < m->n_tets; b++) {
      double bw = 0;
      for (int64_t t = b * SUM_BLOCK; t < m->n_tets && t < (b + 1) * SUM_BLOCK; t++) bw += (double)p.tet_weight[t];
      slack = fmax(slack, bw);
    }
  CHECK(most_weight <= (method == FDEM_PARTITION_BLOCKS ? mean : 1.03 * mean) + slack, "%s, %d parts: the heaviest rank holds %.4f of the mean weight",
        label, parts, most_weight / mean);
  CHECK(edge_cut(m, p.tet_part) == p.edge_cut, "%s, %d parts: edge cut %lld, counted %lld", label, parts,
        (long long)p.edge_cut, (long long)edge_cut(m, p.tet_part));

  /* Every copy of a mesh node on one rank. */
  int64_t n_mesh = 0;
  for (int64_t n = 0; n < m->n_nodes; n++) n_mesh = m->node_origin[n] + 1 > n_mesh ? m->node_origin[n] + 1 : n_mesh;
  int32_t *mesh_owner = malloc((size_t)n_mesh * sizeof *mesh_owner);
  for (int64_t v = 0; v < n_mesh; v++) mesh_owner[v] = -1;
  int split = 0;
  for (int64_t n = 0; n < m->n_nodes; n++) {
    int32_t *o = &mesh_owner[m->node_origin[n]];
    if (*o >= 0 && *o != p.node_part[n]) split = 1;
    *o = p.node_part[n];
  }
  /* (The block method keeps node blocks whole instead.) */
  CHECK(blocks || !split, "%s, %d parts: the copies of a mesh node lie on different ranks", label, parts);

  /* Each rank's local elements and ghost nodes, by stamps. */
  int32_t *stamp = malloc((size_t)m->n_nodes * sizeof *stamp), *mesh_stamp = malloc((size_t)n_mesh * sizeof *mesh_stamp);
  for (int64_t n = 0; n < m->n_nodes; n++) stamp[n] = -1;
  for (int64_t v = 0; v < n_mesh; v++) mesh_stamp[v] = -1;
  int64_t received = 0, sent = 0, local_total = 0, *sent_by = calloc((size_t)parts, sizeof *sent_by);
  for (int r = 0; r < parts; r++) {
    int64_t tets = 0, cracks = 0, ghosts = 0, nodes = 0;
    for (int64_t t = 0; t < m->n_tets; t++)
      if (element_is_local(&m->tet[4 * t], 4, p.node_part, blocks ? p.tet_part[t] : -1, r))
        tets++, ghosts += stamp_ghosts(&m->tet[4 * t], 4, p.node_part, r, stamp, sent_by);
    for (int64_t c = 0; c < m->n_cracks; c++)
      if (element_is_local(&m->cracks[c].node[0][0], 6, p.node_part, blocks ? p.crack_part[c] : -1, r))
        cracks++, ghosts += stamp_ghosts(&m->cracks[c].node[0][0], 6, p.node_part, r, stamp, sent_by);
    int64_t mesh_ghosts = 0, mesh_owned = 0;
    for (int64_t n = 0; n < m->n_nodes; n++) {
      nodes += p.node_part[n] == r;
      int32_t *v = &mesh_stamp[m->node_origin[n]];
      if (stamp[n] == r && *v != 2 * r) *v = 2 * r, mesh_ghosts++; /* a ghost copy: its mesh node once */
    }
    for (int64_t n = 0; n < m->n_nodes; n++) {
      int32_t *v = &mesh_stamp[m->node_origin[n]];
      if (p.node_part[n] == r && *v != 2 * r + 1) *v = 2 * r + 1, mesh_owned++;
    }
    const fdem_partition_part *pr = &p.part[r];
    CHECK(pr->ghost_mesh_nodes == mesh_ghosts && pr->owned_mesh_nodes == mesh_owned,
          "%s, %d parts, rank %d: ghost mesh nodes %lld/%lld, owned %lld/%lld (reported/counted)", label, parts, r,
          (long long)pr->ghost_mesh_nodes, (long long)mesh_ghosts, (long long)pr->owned_mesh_nodes, (long long)mesh_owned);
    CHECK(pr->local_tets == tets && pr->local_cracks == cracks && pr->ghost_nodes == ghosts && pr->owned_nodes == nodes,
          "%s, %d parts, rank %d: local tets %lld/%lld, cracks %lld/%lld, ghosts %lld/%lld, nodes %lld/%lld "
          "(reported/counted)",
          label, parts, r, (long long)pr->local_tets, (long long)tets, (long long)pr->local_cracks, (long long)cracks,
          (long long)pr->ghost_nodes, (long long)ghosts, (long long)pr->owned_nodes, (long long)nodes);
    /* Its neighbours: the owners of its ghost nodes. */
    int neighbours = 0;
    for (int s = 0; s < parts; s++) {
      int64_t from_s = 0;
      for (int64_t n = 0; n < m->n_nodes; n++) from_s += stamp[n] == r && p.node_part[n] == s;
      neighbours += from_s > 0;
    }
    CHECK(pr->neighbours == neighbours, "%s, %d parts: rank %d has %d neighbours, counted %d", label, parts, r,
          pr->neighbours, neighbours);
    /* One connected body: every rank of several borders another. */
    CHECK(parts == 1 || neighbours >= 1, "%s, %d parts: rank %d has no neighbour", label, parts, r);
    received += pr->ghost_nodes, sent += pr->sent_nodes, local_total += tets;
  }
  CHECK(received == sent, "%s, %d parts: %lld ghost nodes received, %lld sent", label, parts, (long long)received,
        (long long)sent);
  for (int r = 0; r < parts; r++)
    CHECK(p.part[r].sent_nodes == sent_by[r], "%s, %d parts: rank %d sends %lld nodes, counted %lld", label, parts, r,
          (long long)p.part[r].sent_nodes, (long long)sent_by[r]);
  CHECK(local_total >= m->n_tets, "%s, %d parts: %lld tets computed of %lld", label, parts, (long long)local_total,
        (long long)m->n_tets);
  if (parts == 1)
    CHECK(received == 0 && p.edge_cut == 0 && p.part[0].local_tets == m->n_tets && p.part[0].local_cracks == m->n_cracks
              && p.imbalance == 1.0,
          "%s: one part: %lld ghosts, cut %lld, imbalance %g", label, (long long)received, (long long)p.edge_cut,
          p.imbalance);
  else
    CHECK(received > 0 && p.edge_cut > 0, "%s, %d parts: no ghost node or no cut face", label, parts);

  /* The same model gives the same partition. */
  CHECK(fdem_partition_build_method(m, parts, adaptive, method, &q, &err) == FDEM_OK, "%s: again: %s", label, err.message);
  if (q.tet_part)
    CHECK(!memcmp(p.tet_part, q.tet_part, (size_t)m->n_tets * sizeof *p.tet_part) &&
              !memcmp(p.node_part, q.node_part, (size_t)m->n_nodes * sizeof *p.node_part),
          "%s, %d parts: a second partition differs", label, parts);
  fdem_partition_free(&q);
  fdem_partition_free(&p);
  free(owned), free(weight), free(mesh_owner), free(stamp), free(mesh_stamp), free(sent_by);
}

static void check_scene(const char *breakable, const char *label)
{
  fdem_scene s;
  fdem_mesh mesh = {0};
  fdem_model m = {0};
  fdem_error err = {0};
  CHECK(test_scene_cavity(&s, "sphere", 0.015, 0.04, breakable, "") == FDEM_OK, "%s: scene", label);
  CHECK(fdem_mesh_generate(&s, &mesh, &err) == FDEM_OK, "%s: mesh: %s", label, err.message);
  CHECK(fdem_model_build(&mesh, &s, &m, &err) == FDEM_OK, "%s: topology: %s", label, err.message);
  printf("%s: %lld tets, %lld nodes, %lld crack elements\n", label, (long long)m.n_tets, (long long)m.n_nodes,
         (long long)m.n_cracks);
  int counts[] = {1, 2, 3, 4, 7};
  for (size_t i = 0; i < sizeof counts / sizeof *counts; i++)
    check_partition(&m, counts[i], s.breakable.adaptive, FDEM_PARTITION_METIS, label);

  fdem_partition p;
  CHECK(fdem_partition_build(&m, 0, 0, &p, &err) == FDEM_ERR_LIMIT && strstr(err.message, "parts"),
        "%s: 0 parts: %s", label, err.message);
  fdem_error_clear(&err);
  CHECK(fdem_partition_build(&m, (int)m.n_tets + 1, 0, &p, &err) == FDEM_ERR_LIMIT && strstr(err.message, "parts"),
        "%s: more parts than tets: %s", label, err.message);
  fdem_model_free(&m);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&s);
}

/* The block method on a model of several blocks (about 14k tets, 28 tet blocks). */
static void check_block_method(void)
{
  fdem_scene s;
  fdem_mesh mesh = {0};
  fdem_model m = {0};
  fdem_error err = {0};
  CHECK(test_scene_cavity(&s, "sphere", 0.006, 0.025, "{\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.02}",
                          "") == FDEM_OK, "blocks: scene");
  CHECK(fdem_mesh_generate(&s, &mesh, &err) == FDEM_OK, "blocks: mesh: %s", err.message);
  CHECK(fdem_model_build(&mesh, &s, &m, &err) == FDEM_OK, "blocks: topology: %s", err.message);
  int64_t nb = (m.n_tets + SUM_BLOCK - 1) / SUM_BLOCK;
  printf("blocks: %lld tets (%lld blocks), %lld nodes, %lld crack elements\n", (long long)m.n_tets, (long long)nb,
         (long long)m.n_nodes, (long long)m.n_cracks);
  CHECK(nb >= 4, "blocks: %lld tet blocks, the test needs 4", (long long)nb);
  for (int parts = 1; parts <= 4; parts++) check_partition(&m, parts, 0, FDEM_PARTITION_BLOCKS, "blocks");
  for (int parts = 1; parts <= 4; parts++) check_partition(&m, parts, 0, FDEM_PARTITION_METIS_BLOCKS, "METIS of the blocks");
  fdem_partition p;
  char expected[64];
  snprintf(expected, sizeof expected, "block of %d tets", SUM_BLOCK);
  CHECK(fdem_partition_build_method(&m, (int)nb + 1, 0, FDEM_PARTITION_BLOCKS, &p, &err) == FDEM_ERR_LIMIT &&
            strstr(err.message, expected),
        "blocks: more parts than blocks: %s", err.message);
  fdem_model_free(&m);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&s);
}

int main(void)
{
  check_block_method();
  check_scene("{\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.03}", "partly breakable");
  check_scene("{\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.03, \"insertion\": \"adaptive\"}",
              "partly breakable, adaptive");
  check_scene("{\"type\": \"none\"}", "unbreakable");
  return test_finish("test_partition");
}
