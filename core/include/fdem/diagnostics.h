/* A list of problems found in an input, each tied to the place it occurred.
 *
 * `where` is a JSON pointer into a scene ("/material/youngs_modulus"), or a
 * location in a file ("mesh.msh:120"). The validator reports every problem it
 * finds, not just the first, so a user fixes a scene in one pass.
 */
#ifndef FDEM_DIAGNOSTICS_H
#define FDEM_DIAGNOSTICS_H

#include <stddef.h>
#include <stdio.h>

typedef struct fdem_diagnostic {
  char where[256];
  char message[384];
} fdem_diagnostic;

typedef struct fdem_diagnostics {
  fdem_diagnostic *items;
  size_t count;
  size_t capacity;
  size_t dropped; /* reports beyond FDEM_DIAGNOSTICS_MAX are counted, not kept */
} fdem_diagnostics;

#define FDEM_DIAGNOSTICS_MAX 200

void fdem_diagnostics_add(fdem_diagnostics *d, const char *where, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
void fdem_diagnostics_clear(fdem_diagnostics *d);
void fdem_diagnostics_free(fdem_diagnostics *d);
/* One line per diagnostic, "where: message". */
void fdem_diagnostics_print(const fdem_diagnostics *d, FILE *out);

#endif
