/* The ghost-node exchange of one rank (core/src/halo.c; docs/scaling.md):
 * which owned nodes it sends to each neighbouring rank and which ghost nodes
 * it receives from each, every step, so that every element at a node it owns
 * can be computed on it. Built from a partition that every rank computes
 * alike (fdem_partition_build is deterministic), so both sides of a pair
 * derive the same lists and no index ever travels: the values go in
 * increasing node order.
 *
 * The exchange itself (fdem_halo_begin / fdem_halo_end) moves up to
 * max_fields node arrays through buffers allocated here, once: a step that
 * exchanges allocates nothing. Without MPI (FDEM_HAVE_MPI off) only one rank
 * exists and a halo has no peers. */
#ifndef FDEM_HALO_H
#define FDEM_HALO_H

#include <stdint.h>

#include "fdem/comm.h"
#include "fdem/error.h"
#include "fdem/mesh.h"
#include "fdem/partition.h"

typedef struct fdem_halo_peer {
  int rank;
  int64_t n_send, n_recv;
  const int64_t *send, *recv; /* node indices, increasing (into the halo's arrays) */
} fdem_halo_peer;

typedef struct fdem_halo {
  int rank, n_peers, max_fields;
  fdem_halo_peer *peer;         /* increasing rank */
  int64_t *index;               /* every peer's send list, then every peer's receive list */
  int64_t n_send, n_recv;       /* totals over the peers */
  double *send_buf, *recv_buf;  /* n_send and n_recv times max_fields */
  void *requests;               /* 2 n_peers MPI requests (over MPI_COMM_WORLD) */
  int open;                     /* fields of the exchange in flight; 0: none */
} fdem_halo;

/* The lists of rank `rank` of partition p (built over model m). */
fdem_status fdem_halo_build(const fdem_model *m, const fdem_partition *p, int rank, int max_fields, fdem_halo *h,
                            fdem_error *err);

/* What ranks compute beyond the partition's rule (every element at a node
 * they own, and their blocks'), for adaptive insertion over ranks. */
typedef struct fdem_halo_extra {
  const int64_t *tet_start; /* n_tets + 1: tet t is also computed on ranks tet_rank[tet_start[t] .. tet_start[t + 1]) */
  const int32_t *tet_rank;
  int by_mesh_node;         /* a ghost brings every copy of its mesh node (the copy a tet reads changes as groups split) */
} fdem_halo_extra;
/* fdem_halo_build with those (extra NULL: none). */
fdem_status fdem_halo_build_extra(const fdem_model *m, const fdem_partition *p, int rank, int max_fields,
                                  const fdem_halo_extra *extra, fdem_halo *h, fdem_error *err);
void fdem_halo_free(fdem_halo *h);

/* Starts sending the owned values of n_fields node arrays (each n_nodes long)
 * to the peers and receiving their ghost values; fdem_halo_end waits and
 * writes the ghosts' entries. Work that reads no ghost may run in between. */
fdem_status fdem_halo_begin(fdem_halo *h, double *const *fields, int n_fields, fdem_error *err);
fdem_status fdem_halo_end(fdem_halo *h, double *const *fields, fdem_error *err);

#endif
