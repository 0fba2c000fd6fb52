/* Domain decomposition of a model (core/src/partition.c): which process
 * (rank) owns each tet and node, what each rank computes beyond what it
 * owns, and what it must receive every step. The first piece of the MPI
 * decomposition (docs/scaling.md); nothing here runs on more than one
 * process yet.
 *
 * The tets are cut by METIS over their face graph, weighted by the work
 * each brings to a step. Every copy of a mesh node is owned by the rank that
 * owns most of the tets at it (the lowest such rank on a tie), so the copies
 * tied into one group by adaptive insertion's dormant faces stay on one rank. A rank computes
 * every tet and crack element at a node it owns (its ghost elements), so
 * each owned node's force is gathered locally, in the same order as in one
 * process; the other nodes of those elements (its ghost nodes) are
 * received every step: position and velocity, 48 bytes each. */
#ifndef FDEM_PARTITION_H
#define FDEM_PARTITION_H

#include <stdint.h>

#include "fdem/error.h"
#include "fdem/mesh.h"

#define FDEM_MAX_PARTS 4096

/* Bytes a ghost node costs per step: position and velocity, 6 doubles. */
#define FDEM_GHOST_NODE_BYTES 48

typedef struct fdem_partition_part {
  int64_t owned_tets, owned_nodes;
  int64_t owned_mesh_nodes;     /* the mesh nodes of those (a group's copies move as one until released) */
  int64_t weight;               /* the owned tets' summed weights (what METIS balanced) */
  double work_ns;               /* the step's estimated cost here, one thread: local tets and crack
                                   elements, owned nodes (the weights' unit costs, partition.c) */
  int64_t local_tets;           /* computed here: every tet at an owned node (owned ones included) */
  int64_t local_cracks;         /* every crack element at an owned node */
  int64_t ghost_nodes;          /* nodes of local elements owned elsewhere: received each step */
  int64_t ghost_mesh_nodes;     /* the mesh nodes of those: adaptive insertion's, while groups are whole */
  int64_t sent_nodes;           /* owned nodes that other ranks hold as ghosts, once per rank */
  int neighbours;               /* ranks it receives from */
} fdem_partition_part;

/* How the tets are cut (docs/scaling.md):
 *  METIS:  METIS over the face graph, each mesh node's copies owned together
 *          by the rank with most of its tets (the smallest ghost layer);
 *  BLOCKS: contiguous runs of the sums' whole blocks (SUM_BLOCK tets along the
 *          Z-order) per rank, each block of nodes and of crack elements
 *          owned whole by the rank with most of its elements; every rank also
 *          computes the elements of the blocks it owns, so that every block is
 *          summed whole on one rank: the one-process bits on any rank count;
 *  METIS_BLOCKS: as BLOCKS, but the tet blocks go to ranks by METIS over
 *          the blocks' graph (a block a vertex with its tets' work, an edge
 *          weighted by the faces two blocks share), not in runs along the curve. */
typedef enum fdem_partition_method { FDEM_PARTITION_METIS, FDEM_PARTITION_BLOCKS, FDEM_PARTITION_METIS_BLOCKS } fdem_partition_method;

typedef struct fdem_partition {
  int parts;
  fdem_partition_method method;
  int64_t n_tets, n_nodes;
  int32_t *tet_part;            /* n_tets: the owning rank */
  int32_t *node_part;           /* n_nodes */
  int32_t *crack_part;          /* BLOCKS: n_cracks, the rank that sums each crack element's block; METIS: NULL */
  int64_t *tet_weight;          /* n_tets: the work weight METIS balanced (docs/scaling.md) */
  fdem_partition_part *part;    /* parts entries */
  int64_t edge_cut;             /* faces between tets of different ranks */
  double imbalance;             /* the largest rank's work_ns over the mean */
} fdem_partition;

/* Cuts the model into `parts` ranks (1..FDEM_MAX_PARTS, at most one per
 * tet). `adaptive` weighs the crack faces as dormant (the check only) rather
 * than as elements. The same model gives the same partition every time. */
fdem_status fdem_partition_build(const fdem_model *model, int parts, int adaptive, fdem_partition *out,
                                 fdem_error *err);
/* The same with the method named (fdem_partition_build: METIS). With
 * BLOCKS, parts is at most the number of tet blocks. */
fdem_status fdem_partition_build_method(const fdem_model *model, int parts, int adaptive, fdem_partition_method method,
                                        fdem_partition *out, fdem_error *err);
void fdem_partition_free(fdem_partition *p);

/* Writes dir/partition.h5 (the model's nodes and tets, each tet's and node's
 * rank, the tets' weights) and dir/partition.xmf, which ParaView opens to
 * show the cut (docs/scaling.md). */
fdem_status fdem_partition_write(const fdem_partition *p, const fdem_model *model, const char *dir, fdem_error *err);

#endif
