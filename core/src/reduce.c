/* Sums that give the same bits for any thread count: fixed blocks summed in
 * parallel, then the block sums added in order. (An OpenMP reduction would
 * add in an order that depends on the thread count.) */
#include "sim_internal.h"

#define SUM_BLOCK 2048

double det_sum(const double *v, int64_t n, double *block_sums)
{
  int64_t nb = (n + SUM_BLOCK - 1) / SUM_BLOCK;
#pragma omp parallel for schedule(static)
  for (int64_t b = 0; b < nb; b++) {
    int64_t end = (b + 1) * SUM_BLOCK < n ? (b + 1) * SUM_BLOCK : n;
    double s = 0;
    for (int64_t i = b * SUM_BLOCK; i < end; i++) s += v[i];
    block_sums[b] = s;
  }
  double total = 0;
  for (int64_t b = 0; b < nb; b++) total += block_sums[b];
  return total;
}
