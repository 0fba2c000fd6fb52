/* Errors crossing the core's boundary.
 *
 * Every fallible core function returns an fdem_status and, when given an
 * fdem_error, fills in a message that names what went wrong (the field, the
 * line, the element). Codes and their default wording come from one X-macro
 * table so that the CLI's exit codes and the daemon's HTTP statuses are
 * derived from the same list.
 */
#ifndef FDEM_ERROR_H
#define FDEM_ERROR_H

#include <stddef.h>

/*        name               exit  summary */
#define FDEM_STATUS_TABLE(X)                                           \
  X(FDEM_OK,                 0, "ok")                                  \
  X(FDEM_ERR_INVALID_SCENE,  2, "invalid scene")                       \
  X(FDEM_ERR_MESH,           2, "meshing failed")                      \
  X(FDEM_ERR_MESH_FILE,      2, "malformed mesh file")                 \
  X(FDEM_ERR_TOPOLOGY,       2, "broken mesh topology")                \
  X(FDEM_ERR_LIMIT,          2, "request exceeds a size limit")        \
  X(FDEM_ERR_NUMERICAL,      3, "numerical failure")                   \
  X(FDEM_ERR_IO,             4, "input/output error")                  \
  X(FDEM_ERR_NOMEM,          5, "out of memory")                       \
  X(FDEM_ERR_CANCELLED,      6, "cancelled")                           \
  X(FDEM_ERR_INTERNAL,       70, "internal error")

typedef enum fdem_status {
#define FDEM_X_ENUM(name, code, text) name,
  FDEM_STATUS_TABLE(FDEM_X_ENUM)
#undef FDEM_X_ENUM
  FDEM_STATUS_COUNT
} fdem_status;

typedef struct fdem_error {
  fdem_status status;
  char message[1024];
} fdem_error;

/* Short fixed wording of a status ("invalid scene"). */
const char *fdem_status_text(fdem_status s);
/* Process exit code the CLI uses for a status (0, 2, 3, ...). */
int fdem_status_exit_code(fdem_status s);

/* Records status and a printf-style message in err (which may be NULL) and
 * returns the status, so that `return fdem_fail(err, ...)` reads naturally.
 * A message already present is kept: the first failure is the cause. */
fdem_status fdem_fail(fdem_error *err, fdem_status s, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

void fdem_error_clear(fdem_error *err);

#endif
