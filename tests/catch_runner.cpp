// Catch2's implementation and the main of every test program, built once
// (the catch_runner object library); the test files include only the header.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

// A test program that must decide something before the session (whether its
// data is there) defines this: a code >= 0 is the exit code, < 0 goes on.
extern "C" int pbrtfilm_test_prelude() __attribute__((weak));

int main(int argc, char** argv) {
  if (pbrtfilm_test_prelude) {
    const int rc = pbrtfilm_test_prelude();
    if (rc >= 0) return rc;
  }
  return Catch::Session().run(argc, argv);
}
