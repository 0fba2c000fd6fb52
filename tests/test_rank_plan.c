/* A simulation divided over MPI ranks (core/src/rank_plan.c) against the same
 * simulation undivided, in the same process: every rank builds both, steps
 * both 15 steps (a velocity, a traction, a fixed face, gravity, damping),
 * gathers the divided one's state, and finds every position, velocity,
 * energy term and reaction bit for bit the undivided one's. Under mpiexec
 * on 2 ranks (quick: the sanitizer build runs it) and 3 (slow). A scene with
 * crack elements is refused by name. */
#include <mpi.h>

#include "fdem/halo.h"
#include "sim_internal.h"
#include "test_util.h"
#include "test_world.h"

#define SCENE                                                                                                    \
  "{\"geometry\": {\"type\": \"box\", \"size\": [0.24, 0.08, 0.08]}, \"mesh\": {\"size_far\": 0.0065},"        \
  " \"material\": {\"density\": 2300, \"youngs_modulus\": 10e9, \"poissons_ratio\": 0.27, \"damping_ratio\": 0.3}," \
  " \"boundary_conditions\": [{\"type\": \"fixed\", \"surface\": \"box_xmin\"},"                               \
  "   {\"type\": \"velocity\", \"surface\": \"box_xmax\", \"component\": \"x\","                                \
  "    \"value\": {\"times\": [0, 5e-6], \"values\": [0, 0.05]}},"                                              \
  "   {\"type\": \"traction\", \"surface\": \"box_ymax\", \"value\": [0, -2e5, 0]}],"                              \
  " \"gravity\": [0, 0, -9.81], \"run\": {\"end_time\": 1e-3, \"output_interval\": 2e-6}}"

static int same(const double *a, const double *b, int64_t n) { return !memcmp(a, b, (size_t)n * sizeof *a); }

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  const int me = fdem_comm_rank(), size = fdem_comm_size();
  world one, ranks;
  fdem_error err = {0};
  CHECK(make_world(&one, SCENE), "the undivided world");
  CHECK(make_world(&ranks, SCENE), "the world to divide");
  CHECK(fdem_sim_distribute(ranks.sim, &err) == FDEM_OK, "distribute: %s", err.message);
  fdem_sim *a = one.sim, *b = ranks.sim;
  const int64_t nn = a->n_nodes, lanes = (a->n_tets + 7) / 8;
  if (me == 0) printf("%d ranks: %lld tets, %lld nodes\n", size, (long long)a->n_tets, (long long)nn);
  if (size > 1) {
    int64_t owned_blocks = 0;
    for (int64_t k = 0; k * SUM_BLOCK_NODES < nn; k++) owned_blocks += b->rank->node_block_own[k];
    printf("rank %d: %lld of %lld lane blocks, %lld node blocks, %lld ghosts\n", me, (long long)b->rank->n_lanes,
           (long long)lanes, (long long)owned_blocks, (long long)b->rank->halo.n_recv);
    CHECK(b->rank->n_lanes < lanes, "rank %d computes every tet", me);
  }
  CHECK(fdem_sim_advance(a, 15, NULL, &err) == FDEM_OK, "undivided: %s", err.message);
  CHECK(fdem_sim_advance(b, 15, NULL, &err) == FDEM_OK, "divided: %s", err.message);
  if (b->rank) CHECK(rank_share_state(b, &err) == FDEM_OK, "share: %s", err.message);
  const double *pa[] = {a->x, a->y, a->z, a->vx, a->vy, a->vz}, *pb[] = {b->x, b->y, b->z, b->vx, b->vy, b->vz};
  for (int k = 0; k < 6; k++)
    CHECK(same(pa[k], pb[k], nn), "rank %d of %d: node field %d differs from the undivided run's", me, size, k);
  CHECK(!memcmp(&a->energy, &b->energy, sizeof a->energy), "rank %d of %d: the energies differ (strain %.17g / %.17g)",
        me, size, a->energy.strain, b->energy.strain);
  CHECK(a->n_reactions == b->n_reactions && a->n_reactions == 2, "two reactions");
  for (int r = 0; r < a->n_reactions && r < b->n_reactions; r++)
    CHECK(same(a->reactions[r].force, b->reactions[r].force, 3), "rank %d: reaction %d differs (%.17g / %.17g)", me, r,
          a->reactions[r].force[0], b->reactions[r].force[0]);
  CHECK(a->energy.kinetic > 0 && a->energy.strain > 0 && a->reactions[0].force[0] != 0, "the bar moved");
  free_world(&one);
  free_world(&ranks);

  /* What the ranks do not divide yet. */
  world cracked;
  CHECK(make_world(&cracked, TEST_PULLED_BAR_SCENE("\"end_time\": 1e-5")), "a breakable bar");
  fdem_error_clear(&err);
  fdem_status st = fdem_sim_distribute(cracked.sim, &err);
  CHECK(size == 1 ? st == FDEM_OK : st == FDEM_ERR_LIMIT && strstr(err.message, "crack elements"),
        "%d ranks, crack elements: %s", size, err.message);
  free_world(&cracked);

  int failed = test_failures, any;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  int rc = test_finish("test_rank_plan");
  MPI_Finalize();
  return rc || any;
}
