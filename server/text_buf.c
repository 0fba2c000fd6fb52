#include "text_buf.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void tb_printf(text_buf *b, const char *fmt, ...)
{
  for (int tries = 0; !b->bad && tries < 2; tries++) {
    va_list ap;
    va_start(ap, fmt);
    size_t room = b->cap - b->len;
    int n = b->p ? vsnprintf(b->p + b->len, room, fmt, ap) : 0;
    va_end(ap);
    if (b->p && n >= 0 && (size_t)n < room) {
      b->len += (size_t)n;
      return;
    }
    if (n < 0) {
      b->bad = 1;
      return;
    }
    size_t cap = b->cap ? 2 * b->cap : 65536;
    while (cap < b->len + (size_t)n + 1) cap *= 2;
    char *q = realloc(b->p, cap);
    if (!q) b->bad = 1;
    else b->p = q, b->cap = cap;
  }
}
