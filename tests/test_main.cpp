#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

// ctest runs every test as its own process, two at a time: each process gets its own
// ::testing::TempDir() (TEST_TMPDIR), so tests that write a fixed file name there cannot race
// (two processes replacing /tmp/kin_tiny.npz at once failed a fresh clone's run). Removed at exit.
int main(int argc, char** argv) {
  const std::filesystem::path base =
      std::getenv("TEST_TMPDIR") ? std::getenv("TEST_TMPDIR") : "/tmp";
  const std::filesystem::path dir = base / ("psp_test_" + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!ec) ::setenv("TEST_TMPDIR", dir.c_str(), 1);
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  if (!ec) std::filesystem::remove_all(dir, ec);
  return rc;
}
