/* The ghost-node exchange and the block sums across ranks (fdem/halo.h),
 * run under mpirun on 1 to 4 ranks (oversubscribed on this machine).
 *  - Every rank meshes the same scene and cuts it the same way, with METIS
 *    and with the block cut: the model's and the partition's checksums agree
 *    on all ranks.
 *  - The lists agree with the partitioner's own counts (ghost nodes,
 *    neighbours) and between ranks (what one sends, the other receives).
 *  - After an exchange every node of every element computed here holds its
 *    owner's value (a value only the owner sets, a function of the node and
 *    the round), and no node beyond those was written: ten rounds, so that
 *    reused buffers and requests are exercised.
 *  - A sum made in blocks, each block on one rank, gathered, gives the same
 *    bits as the one-process sum, on any rank count.
 *  - Misuse (end without begin, too many fields) is an error that says so. */
#include <mpi.h>

#include "fdem/halo.h"
#include "fdem/partition.h"
#include "test_scenes.h"
#include "test_util.h"

static uint64_t mix(uint64_t h, uint64_t v) { return (h ^ v) * 0x100000001b3ULL; }

static uint64_t bits(double x)
{
  uint64_t u;
  memcpy(&u, &x, sizeof u);
  return u;
}

/* Every rank has the same value: the smallest and largest agree. */
static int same_on_all_ranks(uint64_t v)
{
  uint64_t lo, hi;
  MPI_Allreduce(&v, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
  MPI_Allreduce(&v, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
  return lo == hi;
}

static int64_t sum_all(int64_t v)
{
  int64_t s;
  MPI_Allreduce(&v, &s, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  return s;
}

static double owner_value(int64_t n, int round, int field) { return (double)n * 1000.0 + round + 0.25 * field; }

/* block: the rank that sums the element's block (the block cut), or -1. */
static int local_element(const int64_t *nodes, int count, const int32_t *owner, int32_t block, int me)
{
  if (block == me) return 1;
  for (int k = 0; k < count; k++)
    if (owner[nodes[k]] == me) return 1;
  return 0;
}

static void check_exchange(const fdem_model *m, const fdem_partition *p, fdem_halo *h, int me)
{
  const int64_t nn = m->n_nodes;
  double *f[2] = {malloc((size_t)nn * sizeof(double)), malloc((size_t)nn * sizeof(double))};
  uint8_t *needed = calloc((size_t)nn, 1);
  const int blocks = p->method == FDEM_PARTITION_BLOCKS;
  for (int64_t t = 0; t < m->n_tets; t++)
    if (local_element(&m->tet[4 * t], 4, p->node_part, blocks ? p->tet_part[t] : -1, me))
      for (int k = 0; k < 4; k++) needed[m->tet[4 * t + k]] = 1;
  for (int64_t c = 0; c < m->n_cracks; c++)
    if (local_element(&m->cracks[c].node[0][0], 6, p->node_part, blocks ? p->crack_part[c] : -1, me))
      for (int k = 0; k < 6; k++) needed[m->cracks[c].node[k / 3][k % 3]] = 1;
  int64_t ghosts = 0;
  for (int64_t n = 0; n < nn; n++) ghosts += needed[n] && p->node_part[n] != me;
  CHECK(ghosts == h->n_recv, "rank %d: receives %lld nodes, its elements have %lld ghosts", me, (long long)h->n_recv,
        (long long)ghosts);
  fdem_error err = {0};
  for (int round = 0; round < 10; round++) {
    for (int64_t n = 0; n < nn; n++)
      for (int k = 0; k < 2; k++) f[k][n] = p->node_part[n] == me ? owner_value(n, round, k) : NAN;
    CHECK(fdem_halo_begin(h, f, 2, &err) == FDEM_OK, "rank %d: begin: %s", me, err.message);
    CHECK(fdem_halo_end(h, f, &err) == FDEM_OK, "rank %d: end: %s", me, err.message);
    int64_t wrong = 0, extra = 0;
    for (int64_t n = 0; n < nn; n++)
      for (int k = 0; k < 2; k++) {
        if (needed[n]) wrong += f[k][n] != owner_value(n, round, k);
        else extra += !isnan(f[k][n]);
      }
    CHECK(wrong == 0 && extra == 0, "rank %d round %d: %lld ghost values wrong, %lld nodes written beyond the ghosts", me,
          round, (long long)wrong, (long long)extra);
  }
  free(f[0]), free(f[1]), free(needed);
}

/* A sum over the nodes of a value every rank can compute, in fixed blocks
 * as the step sums (sim.c, SUM_BLOCK_NODES), block b made on rank b % size only. */
static void check_block_sum(int64_t nn, int me, int size)
{
  const int64_t B = 2048, nb = (nn + B - 1) / B;
  double *blk = calloc((size_t)nb, sizeof *blk), serial = 0, ranks = 0;
  for (int64_t b = 0; b < nb; b++) {
    double s = 0;
    for (int64_t n = b * B; n < nn && n < (b + 1) * B; n++) s += sin((double)n) * 1e-3 / (1 + (double)(n % 7));
    serial += s;
    if (b % size == me) blk[b] = s;
  }
  fdem_error err = {0};
  CHECK(fdem_comm_gather_blocks(blk, nb, &err) == FDEM_OK, "gather: %s", err.message);
  for (int64_t b = 0; b < nb; b++) ranks += blk[b];
  CHECK(bits(ranks) == bits(serial), "rank %d of %d: the gathered block sum %.17g, one process %.17g", me, size, ranks,
        serial);
  free(blk);
}

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  int me = fdem_comm_rank(), size = fdem_comm_size();
  fdem_scene s;
  fdem_mesh mesh = {0};
  fdem_model m = {0};
  fdem_error err = {0};
  /* 7,457 tets: 4 blocks of 2,048, one a rank for the block cut on 4 ranks. */
  CHECK(test_scene_cavity(&s, "sphere", 0.006, 0.025, "{\"type\": \"distance\", \"surfaces\": [\"cavity\"], \"distance\": 0.02}",
                          "") == FDEM_OK, "scene");
  CHECK(fdem_mesh_generate(&s, &mesh, &err) == FDEM_OK, "mesh: %s", err.message);
  CHECK(fdem_model_build(&mesh, &s, &m, &err) == FDEM_OK, "topology: %s", err.message);
  uint64_t hm = 0;
  for (int64_t n = 0; n < m.n_nodes; n++) hm = mix(mix(mix(hm, bits(m.x0[n])), bits(m.y0[n])), bits(m.z0[n]));
  for (int64_t i = 0; i < 4 * m.n_tets; i++) hm = mix(hm, (uint64_t)m.tet[i]);
  CHECK(same_on_all_ranks(hm), "rank %d: the model differs between ranks", me);

  for (int method = FDEM_PARTITION_METIS; method <= FDEM_PARTITION_BLOCKS; method++) {
    if (me == 0) printf("%s cut:\n", method == FDEM_PARTITION_BLOCKS ? "block" : "METIS");
    fdem_partition p;
    CHECK(fdem_partition_build_method(&m, size, 0, method, &p, &err) == FDEM_OK, "partition: %s", err.message);
    uint64_t hp = 0;
    for (int64_t t = 0; t < m.n_tets; t++) hp = mix(hp, (uint64_t)p.tet_part[t]);
    CHECK(same_on_all_ranks(hp), "rank %d: the partition differs between ranks", me);

    fdem_halo h;
    CHECK(fdem_halo_build(&m, &p, me, 2, &h, &err) == FDEM_OK, "halo: %s", err.message);
    if (me == 0)
      printf("%d ranks: %lld tets, %lld nodes, %lld crack elements\n", size, (long long)m.n_tets, (long long)m.n_nodes,
             (long long)m.n_cracks);
    printf("rank %d: %d peers, sends %lld, receives %lld\n", me, h.n_peers, (long long)h.n_send, (long long)h.n_recv);
    CHECK(h.n_recv == p.part[me].ghost_nodes && h.n_send == p.part[me].sent_nodes,
          "rank %d: receives %lld and sends %lld, the partitioner counted %lld and %lld", me, (long long)h.n_recv,
          (long long)h.n_send, (long long)p.part[me].ghost_nodes, (long long)p.part[me].sent_nodes);
    /* The partitioner's neighbours are the ranks a rank receives from (the block cut may add a peer
     * that is only sent to: an element of a block it sums with no node of its own). */
    int from = 0;
    for (int k = 0; k < h.n_peers; k++) from += h.peer[k].n_recv > 0;
    CHECK(from == p.part[me].neighbours, "rank %d: receives from %d peers, the partitioner counted %d neighbours", me, from,
          p.part[me].neighbours);
    CHECK(sum_all(h.n_send) == sum_all(h.n_recv), "what the ranks send, they receive");
    /* Pairwise: what I send to q is what q receives from me (the counts, through q). */
    for (int k = 0; k < h.n_peers; k++) {
      int64_t mine = h.peer[k].n_send, theirs = -1;
      MPI_Sendrecv(&mine, 1, MPI_INT64_T, h.peer[k].rank, 1, &theirs, 1, MPI_INT64_T, h.peer[k].rank, 1, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE);
      int64_t expect = h.peer[k].n_recv;
      CHECK(theirs == expect, "rank %d: receives %lld from rank %d, which sends %lld", me, (long long)expect,
            h.peer[k].rank, (long long)theirs);
    }
    check_exchange(&m, &p, &h, me);

    double *one[3] = {m.x0, m.y0, m.z0};
    fdem_error_clear(&err);
    CHECK(fdem_halo_end(&h, one, &err) != FDEM_OK && strstr(err.message, "no exchange"), "end without begin: %s",
          err.message);
    fdem_error_clear(&err);
    CHECK(fdem_halo_begin(&h, one, 3, &err) != FDEM_OK && strstr(err.message, "3 fields"), "3 fields in a 2-field halo: %s",
          err.message);
    fdem_halo_free(&h);
    fdem_partition_free(&p);
  }
  check_block_sum(m.n_nodes, me, size);
  check_block_sum(5, me, size); /* fewer blocks than ranks */

  fdem_model_free(&m);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&s);
  int failed = test_failures, any;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  int rc = test_finish("test_halo");
  MPI_Finalize();
  return rc || any;
}
