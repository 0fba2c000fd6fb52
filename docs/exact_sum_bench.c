/* What an order-free sum would cost the step (docs/scaling.md, "Sums across
 * ranks"): ns per term of the step's blocked double sum (core/src/reduce.c)
 * against a fixed-grid sum in 128-bit integers, whose result does not depend
 * on the order of the terms. One thread, 3 million terms (about what the
 * seed case's step sums: tets and crack elements twice, nodes five times).
 *   cc -O3 -march=native -ffp-contract=off docs/exact_sum_bench.c -lm -o /tmp/exact_sum_bench && /tmp/exact_sum_bench */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N 3000000
#define BLOCK 2048

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double blocked(const double *v, int64_t n)
{
  double total = 0;
  for (int64_t b = 0; b < n; b += BLOCK) {
    double s = 0;
    for (int64_t i = b; i < n && i < b + BLOCK; i++) s += v[i];
    total += s;
  }
  return total;
}

/* Each term rounded to a multiple of 2^e (two 64-bit pieces: 2^e and
 * 2^(e+50)), added exactly; one rounding back to double at the end. */
static double fixed_grid(const double *v, int64_t n, int e)
{
  __int128 acc = 0;
  const double up = ldexp(1, -e - 50), lo = ldexp(1, -e), step = ldexp(1, 50);
  for (int64_t i = 0; i < n; i++) {
    double hi = rint(v[i] * up);             /* the 2^(e+50) part */
    double rest = v[i] * lo - hi * step;     /* exact: the remainder at 2^e */
    acc += (__int128)(int64_t)hi * ((__int128)1 << 50) + (int64_t)rint(rest);
  }
  return ldexp((double)acc, e);
}

int main(void)
{
  double *v = malloc(N * sizeof *v);
  srand(1);
  for (int64_t i = 0; i < N; i++) v[i] = ldexp((double)rand() / RAND_MAX - 0.3, -(rand() % 40)) * 1e-3;
  double best[2] = {1e9, 1e9}, r[2] = {0, 0};
  for (int rep = 0; rep < 20; rep++) {
    double t0 = now();
    r[0] = blocked(v, N);
    double t1 = now();
    r[1] = fixed_grid(v, N, -110);
    double t2 = now();
    best[0] = fmin(best[0], t1 - t0), best[1] = fmin(best[1], t2 - t1);
  }
  printf("blocked double sum: %.2f ns per term (%.17g)\n", 1e9 * best[0] / N, r[0]);
  printf("fixed-grid int128 sum: %.2f ns per term (%.17g), %.1f times as long\n", 1e9 * best[1] / N, r[1],
         best[1] / best[0]);
  printf("the step's 3 million terms: %.2f ms against %.2f ms\n", 1e3 * best[1], 1e3 * best[0]);
  free(v);
  return 0;
}
