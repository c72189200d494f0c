// Running the fvr binary from tests: a scratch folder per test and the command's results.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fvr::testing {

struct CommandResult {
  int status = -1;     // exit status, -1 when killed by a signal
  std::string out;     // stdout
  std::string err;     // stderr
  std::string output;  // stdout then stderr
};

// A fixture with a fresh folder for the test's files and `run` for the binary.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() /
        ("fvr_" +
         std::string(::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name()) +
         "_" + std::to_string(::getpid()) + "_" +
         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Runs `fvr ARGS` with stdout and stderr captured.
  CommandResult run(const std::string& args) const { return run_program(FVR_BINARY, args); }

  // Runs `PROGRAM ARGS` with stdout and stderr captured.
  CommandResult run_program(const std::string& program, const std::string& args) const {
    const std::string out = path(".stdout"), err = path(".stderr");
    const std::string cmd = program + " " + args + " > " + out + " 2> " + err;
    CommandResult r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    std::ifstream o(out), e(err);
    r.out.assign(std::istreambuf_iterator<char>(o), {});
    r.err.assign(std::istreambuf_iterator<char>(e), {});
    r.output = r.out + r.err;
    return r;
  }

  std::filesystem::path dir_;
};

}  // namespace fvr::testing
