// Small helpers shared by the tests: temporary directories and file text.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace colibri::testing {

/// A fresh directory under the system's temporary directory, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    // The process id keeps two runs of the suite (two checkouts, say) out of each other's files.
    std::string name = std::string("colibri_") + info->test_suite_name() + "_" + info->name() + "_" +
                       std::to_string(::getpid());
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::filesystem::path operator/(const std::string& f) const { return path_ / f; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream o(p, std::ios::binary);
  o << text;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream i(p, std::ios::binary);
  std::ostringstream s;
  s << i.rdbuf();
  return s.str();
}

/// Exit status and output of the `colibri` executable run with `args` (stdout and stderr go to
/// files in `dir`).
struct CliResult {
  int status = -1;
  std::string out;
  std::string err;
};
CliResult run_colibri(const std::string& args, const std::filesystem::path& dir);

/// The fixtures directory, or empty when absent.
inline std::filesystem::path fixtures_dir() {
  const std::filesystem::path p(COLIBRI_FIXTURES_DIR);
  return std::filesystem::exists(p / "ardrone") ? p / "ardrone" : std::filesystem::path();
}

inline CliResult run_colibri(const std::string& args, const std::filesystem::path& dir) {
  const auto out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = std::string(COLIBRI_BINARY) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read_text(out), read_text(err)};
}

}  // namespace colibri::testing
