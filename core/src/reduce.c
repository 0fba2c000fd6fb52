/* Sums that give the same bits for any thread count: fixed blocks summed in
 * parallel, then the block sums added in order. (An OpenMP reduction would
 * add in an order that depends on the thread count.) */
#include "sim_internal.h"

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

void det_sum2(const double *a, const double *b, int64_t n, int diff, double *block_sums, double *sum_a, double *sum_b)
{
  int64_t nb = (n + SUM_BLOCK - 1) / SUM_BLOCK;
  double *sa = block_sums, *sb = block_sums + nb;
#pragma omp parallel for schedule(static)
  for (int64_t blk = 0; blk < nb; blk++) {
    int64_t end = (blk + 1) * SUM_BLOCK < n ? (blk + 1) * SUM_BLOCK : n;
    double x = 0, y = 0;
    if (diff)
      for (int64_t i = blk * SUM_BLOCK; i < end; i++) x += a[i], y += b[i] - a[i];
    else
      for (int64_t i = blk * SUM_BLOCK; i < end; i++) x += a[i], y += b[i];
    sa[blk] = x, sb[blk] = y;
  }
  double ta = 0, tb = 0;
  for (int64_t blk = 0; blk < nb; blk++) ta += sa[blk], tb += sb[blk];
  *sum_a = ta, *sum_b = tb;
}

fdem_status det_sum2_ranks(const double *a, const double *b, int64_t n, int diff, double *block_sums, const uint8_t *own,
                           double *sum_a, double *sum_b, fdem_error *err)
{
  int64_t nb = (n + SUM_BLOCK - 1) / SUM_BLOCK;
  double *sa = block_sums, *sb = block_sums + nb;
#pragma omp parallel for schedule(static)
  for (int64_t blk = 0; blk < nb; blk++) {
    int64_t end = (blk + 1) * SUM_BLOCK < n ? (blk + 1) * SUM_BLOCK : n;
    double x = 0, y = 0;
    if (own[blk]) {
      if (diff)
        for (int64_t i = blk * SUM_BLOCK; i < end; i++) x += a[i], y += b[i] - a[i];
      else
        for (int64_t i = blk * SUM_BLOCK; i < end; i++) x += a[i], y += b[i];
    }
    sa[blk] = x, sb[blk] = y;
  }
  fdem_status st = fdem_comm_gather_blocks(block_sums, 2 * nb, err);
  double ta = 0, tb = 0;
  for (int64_t blk = 0; blk < nb; blk++) ta += sa[blk], tb += sb[blk];
  *sum_a = ta, *sum_b = tb;
  return st;
}
