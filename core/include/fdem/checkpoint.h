/* Checkpoint and restart: the whole mutable state of a simulation, so that
 * a run resumed from a checkpoint ends with bitwise the same state as one
 * never stopped (tested). The host may store a blob of its own with it
 * (the CLI keeps the lengths of its output files there). */
#ifndef FDEM_CHECKPOINT_H
#define FDEM_CHECKPOINT_H

#include <stddef.h>

#include "fdem/sim.h"

/* Writes atomically (temporary name, fsync, rename). */
fdem_status fdem_checkpoint_write(const fdem_sim *sim, const char *path, const void *host, size_t host_len,
                                  fdem_error *err);
/* Restores into a simulation created from the same scene and mesh; refuses a
 * checkpoint of another scene, mesh or version, and a truncated one. */
fdem_status fdem_checkpoint_read(fdem_sim *sim, const char *path, void *host, size_t host_cap, size_t *host_len,
                                 fdem_error *err);

#endif
