/* The artifact digest of files holding the FIPS 180-4 examples (and an
 * empty file, and one past the read buffer), against the standard's values. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sha256.h"

static int failures = 0;

static void expect(const char *msg, size_t repeat, const char *want)
{
  char path[] = "/tmp/fdem-sha256-XXXXXX", hex[65] = "";
  int fd = mkstemp(path);
  FILE *f = fd >= 0 ? fdopen(fd, "wb") : NULL;
  size_t n = strlen(msg);
  for (size_t r = 0; f && r < repeat; r++) fwrite(msg, 1, n, f);
  if (f) fclose(f);
  int64_t size = -1;
  int rc = sha256_file(path, hex, &size);
  unlink(path);
  if (rc != 0 || strcmp(hex, want) || size != (int64_t)(n * repeat)) {
    printf("FAIL: sha256 of \"%.20s\" x %zu = %s (%lld bytes), want %s\n", msg, repeat, hex, (long long)size, want);
    failures++;
  }
}

int main(void)
{
  expect("", 1, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  expect("abc", 1, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  expect("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq", 1,
         "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  expect("a", 1000000, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  char hex[65];
  int64_t size;
  if (sha256_file("/nonexistent/fdem", hex, &size) == 0) {
    printf("FAIL: a missing file has a digest\n");
    failures++;
  }
  printf("test_sha256: %d failed\n", failures);
  return failures != 0;
}
