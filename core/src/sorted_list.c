/* Sorting of the index lists that grow a few items at a time inside the
 * step (free faces, contactors). In place, because the step allocates
 * nothing and the library's qsort may allocate a buffer. */
#include "sim_internal.h"

/* Shell sort with Ciura's gaps (extended by 2.25x): close to n log n on the
 * nearly sorted lists it gets (a sorted list plus a few new items). */
void sort_indices(int64_t *a, int64_t n)
{
  int64_t gaps[48] = {1, 4, 10, 23, 57, 132, 301, 701};
  int ng = 8;
  while (ng < 48 && gaps[ng - 1] * 9 / 4 < n) {
    gaps[ng] = gaps[ng - 1] * 9 / 4;
    ng++;
  }
  for (int g = ng - 1; g >= 0; g--) {
    int64_t gap = gaps[g];
    for (int64_t i = gap; i < n; i++) {
      int64_t v = a[i], j = i;
      for (; j >= gap && a[j - gap] > v; j -= gap) a[j] = a[j - gap];
      a[j] = v;
    }
  }
}
