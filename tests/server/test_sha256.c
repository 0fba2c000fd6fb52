/* SHA-256 against the FIPS 180-4 examples, fed whole and byte by byte. */
#include <stdio.h>
#include <string.h>

#include "sha256.h"

static int failures = 0;

static void expect(const char *msg, size_t repeat, const char *want)
{
  for (int bytewise = 0; bytewise < 2; bytewise++) {
    sha256_ctx c;
    char hex[65];
    sha256_init(&c);
    size_t n = strlen(msg);
    for (size_t r = 0; r < repeat; r++) {
      if (bytewise)
        for (size_t i = 0; i < n; i++) sha256_update(&c, msg + i, 1);
      else
        sha256_update(&c, msg, n);
    }
    sha256_final(&c, hex);
    if (strcmp(hex, want)) {
      printf("FAIL: sha256(\"%.20s\" x %zu)%s = %s, want %s\n", msg, repeat, bytewise ? " bytewise" : "", hex, want);
      failures++;
    }
  }
}

int main(void)
{
  expect("", 1, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  expect("abc", 1, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  expect("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq", 1,
         "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  expect("a", 1000000, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  printf("test_sha256: %d failed\n", failures);
  return failures != 0;
}
