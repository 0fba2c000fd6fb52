/* The process side of a run over MPI ranks (fdem/comm.h). */
#include "fdem/comm.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifdef FDEM_HAVE_MPI
#include <mpi.h>
#endif

int fdem_comm_launched(void) { return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE") || getenv("PMIX_RANK"); }

fdem_status fdem_comm_start(int *argc, char ***argv, fdem_error *err)
{
#ifdef FDEM_HAVE_MPI
  if (MPI_Init(argc, argv) != MPI_SUCCESS) return fdem_fail(err, FDEM_ERR_IO, "MPI_Init failed");
  return FDEM_OK;
#else
  (void)argc, (void)argv;
  return fdem_fail(err, FDEM_ERR_LIMIT, "started by mpirun, but this build has no MPI (FDEM_MPI); run it alone");
#endif
}

void fdem_comm_stop(int failed)
{
#ifdef FDEM_HAVE_MPI
  int up = 0, down = 0;
  MPI_Initialized(&up);
  MPI_Finalized(&down);
  if (!up || down) return;
  if (failed && fdem_comm_size() > 1) MPI_Abort(MPI_COMM_WORLD, 1);
  MPI_Finalize();
#else
  (void)failed;
#endif
}

fdem_status fdem_comm_share_text(char **text, size_t *len, fdem_error *err)
{
#ifdef FDEM_HAVE_MPI
  if (fdem_comm_size() > 1) {
    unsigned long long n = *len;
    if (MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD) != MPI_SUCCESS || n > (1ull << 30))
      return fdem_fail(err, FDEM_ERR_IO, "sharing the scene between ranks failed");
    if (fdem_comm_rank() > 0) {
      *len = (size_t)n;
      if (!(*text = malloc((size_t)n + 1))) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the scene");
      (*text)[n] = 0;
    }
    if (MPI_Bcast(*text, (int)n, MPI_CHAR, 0, MPI_COMM_WORLD) != MPI_SUCCESS)
      return fdem_fail(err, FDEM_ERR_IO, "sharing the scene between ranks failed");
  }
#else
  (void)text, (void)len;
#endif
  (void)err;
  return FDEM_OK;
}

fdem_status fdem_comm_hosts(char *out, size_t cap, fdem_error *err)
{
  enum { NAME = 256 };
  char me[NAME] = {0};
  if (gethostname(me, NAME - 1) != 0) snprintf(me, NAME, "unknown");
  if (cap) out[0] = 0;
#ifdef FDEM_HAVE_MPI
  int size = fdem_comm_size();
  if (size > 1) {
    char *all = malloc((size_t)size * NAME);
    if (!all) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory for the ranks' host names");
    if (MPI_Allgather(me, NAME, MPI_CHAR, all, NAME, MPI_CHAR, MPI_COMM_WORLD) != MPI_SUCCESS) {
      free(all);
      return fdem_fail(err, FDEM_ERR_IO, "gathering the ranks' host names failed");
    }
    size_t at = 0;
    for (int r = 0; r < size && at < cap; r++) {
      int k = snprintf(out + at, cap - at, "%s%.*s", r ? "\n" : "", NAME - 1, all + (size_t)r * NAME);
      at += k > 0 ? (size_t)k : 0;
    }
    free(all);
    return FDEM_OK;
  }
#endif
  (void)err;
  snprintf(out, cap, "%s", me);
  return FDEM_OK;
}

fdem_status fdem_comm_gather_blocks(double *block_sums, int64_t n, fdem_error *err)
{
  for (int64_t i = 0; i < n; i++) block_sums[i] += 0.0; /* -0 + 0 = +0: the sign a sum across ranks gives */
#ifdef FDEM_HAVE_MPI
  if (fdem_comm_size() > 1) {
    for (int64_t done = 0; done < n;) { /* counts are int */
      int chunk = n - done > (1 << 30) ? 1 << 30 : (int)(n - done);
      if (MPI_Allreduce(MPI_IN_PLACE, block_sums + done, chunk, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD) != MPI_SUCCESS)
        return fdem_fail(err, FDEM_ERR_IO, "the sum across ranks failed");
      done += chunk;
    }
  }
#endif
  (void)err;
  return FDEM_OK;
}

fdem_status fdem_comm_allgather(double *buf, const int *counts, const int *displs, fdem_error *err)
{
#ifdef FDEM_HAVE_MPI
  if (fdem_comm_size() > 1 &&
      MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, buf, counts, displs, MPI_DOUBLE, MPI_COMM_WORLD) != MPI_SUCCESS)
    return fdem_fail(err, FDEM_ERR_IO, "sharing the state between ranks failed");
#else
  (void)buf, (void)counts, (void)displs;
#endif
  (void)err;
  return FDEM_OK;
}

fdem_status fdem_comm_allgather_int(int mine, int *all, fdem_error *err)
{
#ifdef FDEM_HAVE_MPI
  if (fdem_comm_size() > 1) {
    if (MPI_Allgather(&mine, 1, MPI_INT, all, 1, MPI_INT, MPI_COMM_WORLD) != MPI_SUCCESS)
      return fdem_fail(err, FDEM_ERR_IO, "sharing counts between ranks failed");
    return FDEM_OK;
  }
#endif
  all[0] = mine;
  (void)err;
  return FDEM_OK;
}

fdem_status fdem_comm_min_i64(int64_t *v, fdem_error *err)
{
#ifdef FDEM_HAVE_MPI
  if (fdem_comm_size() > 1 && MPI_Allreduce(MPI_IN_PLACE, v, 1, MPI_INT64_T, MPI_MIN, MPI_COMM_WORLD) != MPI_SUCCESS)
    return fdem_fail(err, FDEM_ERR_IO, "the minimum across ranks failed");
#else
  (void)v;
#endif
  (void)err;
  return FDEM_OK;
}

int fdem_comm_rank(void)
{
#ifdef FDEM_HAVE_MPI
  int up = 0, r = 0;
  MPI_Initialized(&up);
  if (up) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
#else
  return 0;
#endif
}

int fdem_comm_size(void)
{
#ifdef FDEM_HAVE_MPI
  int up = 0, n = 1;
  MPI_Initialized(&up);
  if (up) MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
#else
  return 1;
#endif
}
