#include "fdem/diagnostics.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

void fdem_diagnostics_add(fdem_diagnostics *d, const char *where, const char *fmt, ...)
{
  if (d->count >= FDEM_DIAGNOSTICS_MAX) {
    d->dropped++;
    return;
  }
  if (d->count == d->capacity) {
    size_t cap = d->capacity ? 2 * d->capacity : 8;
    fdem_diagnostic *p = realloc(d->items, cap * sizeof *p);
    if (!p) {
      d->dropped++;
      return;
    }
    d->items = p;
    d->capacity = cap;
  }
  fdem_diagnostic *it = &d->items[d->count++];
  snprintf(it->where, sizeof it->where, "%s", where);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(it->message, sizeof it->message, fmt, ap);
  va_end(ap);
}

void fdem_diagnostics_clear(fdem_diagnostics *d)
{
  d->count = 0;
  d->dropped = 0;
}

void fdem_diagnostics_free(fdem_diagnostics *d)
{
  free(d->items);
  memset(d, 0, sizeof *d);
}

void fdem_diagnostics_print(const fdem_diagnostics *d, FILE *out)
{
  for (size_t i = 0; i < d->count; i++)
    fprintf(out, "%s: %s\n", d->items[i].where[0] ? d->items[i].where : "/", d->items[i].message);
  if (d->dropped)
    fprintf(out, "(%zu more problems not shown)\n", d->dropped);
}
