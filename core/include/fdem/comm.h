/* The process side of a run over MPI ranks: starting and ending MPI, and
 * the few collective operations the run needs beyond the ghost exchange
 * (fdem/halo.h). Every function works without MPI too (one process, rank 0
 * of 1), so that callers need no #ifdef. */
#ifndef FDEM_COMM_H
#define FDEM_COMM_H

#include <stddef.h>
#include <stdint.h>

#include "fdem/error.h"

/* Whether this process was started by an MPI launcher (mpirun, mpiexec):
 * Open MPI's, MPICH's and PMIx's launchers say so in the environment. */
int fdem_comm_launched(void);
/* MPI_Init for a process that fdem_comm_launched. FDEM_ERR_LIMIT
 * (message set) when this build has no MPI. */
fdem_status fdem_comm_start(int *argc, char ***argv, fdem_error *err);
/* MPI_Finalize; after a failure on more than one rank MPI_Abort, which ends
 * the other ranks too (they would wait for this one at their next step). */
void fdem_comm_stop(int failed);

/* Rank 0's text (*text, *len) to every rank: the others get a malloc'd
 * copy in *text (the caller frees it). In place on rank 0. */
fdem_status fdem_comm_share_text(char **text, size_t *len, fdem_error *err);
/* The host each rank runs on, in rank order, one name per rank separated
 * by newlines (collective; a single process: its own host name). */
fdem_status fdem_comm_hosts(char *out, size_t cap, fdem_error *err);

/* Sums per block that ranks computed apart: every block's value is nonzero on
 * at most its one owning rank (others pass 0), so the sum across ranks is
 * that value exactly, and the caller's block-order total is the same bits on
 * any rank count. -0 becomes +0 on every rank count alike. In place; n
 * values. Without MPI: only the zeros' sign. */
fdem_status fdem_comm_gather_blocks(double *block_sums, int64_t n, fdem_error *err);

/* Every rank's segment of buf (counts[r] values at displs[r]) to every
 * rank, in place. Without MPI: nothing to do. */
fdem_status fdem_comm_allgather(double *buf, const int *counts, const int *displs, fdem_error *err);
/* Every rank's `mine`, in rank order, into all (one per rank). */
fdem_status fdem_comm_allgather_int(int mine, int *all, fdem_error *err);
/* The smallest of every rank's v, in place. */
fdem_status fdem_comm_min_i64(int64_t *v, fdem_error *err);

/* This process's rank and the number of ranks (0 and 1 without MPI or
 * before MPI_Init). */
int fdem_comm_rank(void);
int fdem_comm_size(void);

#endif
