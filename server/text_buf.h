/* A growing text buffer for answers written by hand (CSV, compact JSON
 * arrays): printf onto its end; `bad` once memory ran out. */
#ifndef FDEMD_TEXT_BUF_H
#define FDEMD_TEXT_BUF_H

#include <stddef.h>

typedef struct text_buf {
  char *p;
  size_t len, cap;
  int bad;
} text_buf;

void tb_printf(text_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
