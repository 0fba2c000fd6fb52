/* Minimal test harness: CHECK records a failure and goes on; a test program
 * exits non-zero when any check failed. Tolerances are stated at each use. */
#ifndef FDEM_TEST_UTIL_H
#define FDEM_TEST_UTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int test_failures = 0;
static int test_checks = 0;

#define CHECK(cond, ...)                                                  \
  do {                                                                    \
    test_checks++;                                                        \
    if (!(cond)) {                                                        \
      test_failures++;                                                    \
      fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                       \
      fputc('\n', stderr);                                                \
    }                                                                     \
  } while (0)

/* A file's whole text, malloc'd and NUL-terminated; NULL when it cannot be read. */
static inline char *test_read_text(const char *path)
{
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = n >= 0 ? malloc((size_t)n + 1) : NULL;
  if (s && fread(s, 1, (size_t)n, f) != (size_t)n) free(s), s = NULL;
  if (s) s[n] = '\0';
  fclose(f);
  return s;
}

/* |got - want| <= tol_rel * |want| */
#define CHECK_REL(got, want, tol_rel, what)                                             \
  CHECK(fabs((double)(got) - (double)(want)) <= (tol_rel) * fabs((double)(want)),      \
        "%s: got %.9g, want %.9g (tolerance %.3g relative, error %.3g)", what, (double)(got), \
        (double)(want), (double)(tol_rel), fabs((double)(got) - (double)(want)) / fabs((double)(want)))

static inline int test_finish(const char *name)
{
  printf("%s: %d checks, %d failed\n", name, test_checks, test_failures);
  return test_failures ? 1 : 0;
}

#endif
