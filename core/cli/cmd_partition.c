/* fdem partition: how a scene's model would be cut for N processes, and
 * what each would compute and receive per step (docs/scaling.md). */
#include <stdio.h>
#include <stdlib.h>
#include <errno.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "fdem/mesh.h"
#include "fdem/partition.h"
#include "fdem/sim.h"

#define MAX_COUNTS 64

void usage_partition(FILE *out)
{
  fprintf(out, "usage: fdem partition SCENE.json [--parts LIST] [--method metis|blocks|metis-blocks]\n"
               "                      [--insertion initial|adaptive] [--ranks] [--write DIR]\n\n"
               "Cuts the scene's model for each part count in LIST (default 2,4,8,16), weighted\n"
               "by each tet's work in a step, and prints one CSV row each. --method metis (the\n"
               "default): METIS over the tets' face graph; blocks (what runs over MPI ranks\n"
               "use): contiguous runs of the sums' whole blocks of 512 tets along the Z-order,\n"
               "so that every block is summed on one rank; metis-blocks: whole blocks too,\n"
               "placed by METIS over the blocks' graph (docs/scaling.md). The row:\n"
               "  parts,tets,nodes,edge_cut,imbalance,redundancy,max_ghost_nodes,mean_ghost_nodes,\n"
               "  max_bytes_in,mean_bytes_in,max_ghost_mesh_nodes,max_neighbours,seconds\n"
               "imbalance: the largest rank's estimated step cost (its owned and ghost elements\n"
               "and its nodes) over the mean; redundancy: the tets computed\n"
               "on all ranks (owned and ghost) over the tets; bytes_in: what a rank receives per\n"
               "step (position and velocity of its ghost nodes, %d bytes each); ghost mesh nodes:\n"
               "the mesh nodes of those, what adaptive insertion needs while its groups are whole.\n"
               "--insertion weighs the crack faces as elements (initial) or as dormant faces\n"
               "(adaptive; default: the scene's breakable.insertion). --ranks adds one row per\n"
               "rank: rank,owned_tets,owned_nodes,owned_mesh_nodes,weight,work_ns,local_tets,\n"
               "local_cracks,ghost_nodes,ghost_mesh_nodes,sent_nodes,neighbours.\n"
               "--write DIR (one part count) saves DIR/partition.h5 and DIR/partition.xmf: the\n"
               "model with each tet's and node's rank and each tet's weight, for ParaView.\n",
          FDEM_GHOST_NODE_BYTES);
}

static void print_rows(const fdem_partition *p, double seconds, int ranks)
{
  int64_t most = 0, sum = 0, local = 0, most_mesh = 0;
  int nbr = 0;
  for (int r = 0; r < p->parts; r++) {
    const fdem_partition_part *q = &p->part[r];
    most = q->ghost_nodes > most ? q->ghost_nodes : most;
    sum += q->ghost_nodes, local += q->local_tets;
    most_mesh = q->ghost_mesh_nodes > most_mesh ? q->ghost_mesh_nodes : most_mesh;
    nbr = q->neighbours > nbr ? q->neighbours : nbr;
  }
  double mean = (double)sum / p->parts;
  printf("%d,%lld,%lld,%lld,%.4f,%.4f,%lld,%.1f,%lld,%.0f,%lld,%d,%.3f\n", p->parts, (long long)p->n_tets,
         (long long)p->n_nodes, (long long)p->edge_cut, p->imbalance, (double)local / (double)p->n_tets,
         (long long)most, mean, (long long)most * FDEM_GHOST_NODE_BYTES, mean * FDEM_GHOST_NODE_BYTES,
         (long long)most_mesh, nbr, seconds);
  if (!ranks) return;
  printf("rank,owned_tets,owned_nodes,owned_mesh_nodes,weight,work_ns,local_tets,local_cracks,ghost_nodes,"
         "ghost_mesh_nodes,sent_nodes,neighbours\n");
  for (int r = 0; r < p->parts; r++) {
    const fdem_partition_part *q = &p->part[r];
    printf("%d,%lld,%lld,%lld,%lld,%.0f,%lld,%lld,%lld,%lld,%lld,%d\n", r, (long long)q->owned_tets,
           (long long)q->owned_nodes, (long long)q->owned_mesh_nodes, (long long)q->weight, q->work_ns,
           (long long)q->local_tets, (long long)q->local_cracks, (long long)q->ghost_nodes, (long long)q->ghost_mesh_nodes,
           (long long)q->sent_nodes, q->neighbours);
  }
}

int cmd_partition(int argc, char **argv)
{
  const char *path = NULL, *list = "2,4,8,16", *mode = NULL, *write_dir = NULL, *method = "metis";
  int ranks = 0;
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    int takes_value = !strcmp(a, "--parts") || !strcmp(a, "--insertion") || !strcmp(a, "--write") || !strcmp(a, "--method");
    if (takes_value && i + 1 >= argc) {
      fprintf(stderr, "partition: %s needs a value\n", a);
      return 1;
    }
    if (!strcmp(a, "--parts")) list = argv[++i];
    else if (!strcmp(a, "--insertion")) mode = argv[++i];
    else if (!strcmp(a, "--write")) write_dir = argv[++i];
    else if (!strcmp(a, "--method")) method = argv[++i];
    else if (!strcmp(a, "--ranks")) ranks = 1;
    else if (a[0] == '-') {
      fprintf(stderr, "partition: unknown option \"%s\" (fdem partition --help)\n", a);
      return 1;
    } else if (path) {
      fprintf(stderr, "partition: one scene at a time, got \"%s\" and \"%s\"\n", path, a);
      return 1;
    } else path = a;
  }
  if (!path) {
    fprintf(stderr, "partition: missing SCENE.json\n");
    usage_partition(stderr);
    return 1;
  }
  if (mode && strcmp(mode, "initial") && strcmp(mode, "adaptive")) {
    fprintf(stderr, "partition: --insertion takes initial or adaptive, got \"%s\"\n", mode);
    return 1;
  }
  if (strcmp(method, "metis") && strcmp(method, "blocks") && strcmp(method, "metis-blocks")) {
    fprintf(stderr, "partition: --method takes metis, blocks or metis-blocks, got \"%s\"\n", method);
    return 1;
  }
  fdem_partition_method how = !strcmp(method, "blocks")         ? FDEM_PARTITION_BLOCKS
                              : !strcmp(method, "metis-blocks") ? FDEM_PARTITION_METIS_BLOCKS
                                                                : FDEM_PARTITION_METIS;
  int counts[MAX_COUNTS], n_counts = 0;
  for (const char *c = list;;) { /* a comma-separated list of counts, no empty entry */
    char *end = (char *)c;
    long v = c[0] >= '0' && c[0] <= '9' ? strtol(c, &end, 10) : 0;
    if (v < 1 || v > FDEM_MAX_PARTS || (*end && *end != ',') || n_counts == MAX_COUNTS) {
      fprintf(stderr, "partition: --parts takes a list of at most %d counts from 1 to %d, got \"%s\"\n", MAX_COUNTS,
              FDEM_MAX_PARTS, list);
      return 1;
    }
    counts[n_counts++] = (int)v;
    if (!*end) break;
    c = end + 1;
  }
  if (write_dir && n_counts != 1) {
    fprintf(stderr, "partition: --write takes one part count in --parts, got \"%s\"\n", list);
    return 1;
  }
  fdem_scene scene;
  int rc = cli_load_scene(path, &scene);
  if (rc) return rc;
  int adaptive = mode ? !strcmp(mode, "adaptive") : scene.breakable.adaptive;
  if (scene.breakable.type != FDEM_BREAK_NONE) scene.breakable.adaptive = adaptive; /* the model a run in that mode numbers */
  fdem_error err = {0};
  fdem_mesh mesh = {0};
  fdem_model model = {0};
  fdem_status st = fdem_mesh_for_scene(&scene, &mesh, &err);
  if (st == FDEM_OK) st = fdem_model_build(&mesh, &scene, &model, &err);
  if (st == FDEM_OK)
    printf("parts,tets,nodes,edge_cut,imbalance,redundancy,max_ghost_nodes,mean_ghost_nodes,max_bytes_in,"
           "mean_bytes_in,max_ghost_mesh_nodes,max_neighbours,seconds\n");
  for (int i = 0; st == FDEM_OK && i < n_counts; i++) {
    fdem_partition p;
    double t0 = fdem_now();
    st = fdem_partition_build_method(&model, counts[i], adaptive, how, &p, &err);
    if (st != FDEM_OK) break;
    print_rows(&p, fdem_now() - t0, ranks);
    if (write_dir && mkdir(write_dir, 0777) != 0 && errno != EEXIST)
      st = fdem_fail(&err, FDEM_ERR_IO, "%s: cannot create the folder: %s", write_dir, strerror(errno));
    else if (write_dir) st = fdem_partition_write(&p, &model, write_dir, &err);
    fdem_partition_free(&p);
  }
  if (st != FDEM_OK) fprintf(stderr, "%s: %s: %s\n", path, fdem_status_text(st), err.message);
  fdem_model_free(&model);
  fdem_mesh_free(&mesh);
  fdem_scene_free(&scene);
  return fdem_status_exit_code(st);
}
