// Transfer function files: the JSON form {"points": [[value, r, g, b], ...]} and its errors.
#include <gtest/gtest.h>

#include <unistd.h>
#include <array>
#include <filesystem>
#include <fstream>
#include <string>

#include "fvr/error.h"
#include "fvr/io/transfer_function.h"

using namespace fvr;
using fvr::io::parse_transfer_function;

namespace {

// The expected message is part of the UsageError.
void expect_parse_error(const std::string& json, const std::string& text) {
  try {
    parse_transfer_function(json);
    ADD_FAILURE() << "no error for " << json;
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << json << ": " << e.what();
  }
}

}  // namespace

TEST(TransferFunction, ParsesJson) {
  const TransferFunction tf = parse_transfer_function(
      R"({"comment": "ignored", "points": [[0, 0, 0, 0], [0.5, 1, 0, 0.25], [2, 1, 1, 1e-3]]})");
  ASSERT_EQ(tf.points.size(), 3u);
  EXPECT_EQ(tf.points[1], (std::array<double, 4>{0.5, 1, 0, 0.25}));
  EXPECT_EQ(tf.points[2][3], 1e-3);
  EXPECT_EQ(tf(1.25), (std::array<double, 3>{1, 0.5, 0.25 + 0.5 * (1e-3 - 0.25)}));
}

TEST(TransferFunction, ParseErrors) {
  expect_parse_error("", "not valid JSON");
  expect_parse_error("{\"points\": [[0, 1, 1, 1]", "not valid JSON");
  expect_parse_error("points: 1", "not valid JSON");
  expect_parse_error("{}", "no \"points\"");
  expect_parse_error("[[0, 1, 1, 1]]", "no \"points\"");
  expect_parse_error("{\"points\": []}", "non-empty array");
  expect_parse_error("{\"points\": 3}", "non-empty array");
  expect_parse_error("{\"points\": [[0, 1, 1]]}", "point 1 is [0,1,1]; each point must be 4");
  expect_parse_error("{\"points\": [[0, 0, 0, 0], [1, 1, 1, \"a\"]]}", "point 2");
  expect_parse_error("{\"points\": [[0, 0, 0, 0], 5]}", "point 2");
  expect_parse_error("{\"points\": [[0, 0, 0, 0, 0]]}", "4 finite numbers");
  expect_parse_error("{\"points\": [[1e999, 0, 0, 0]]}", "");  // overflow: JSON error or non-finite
  expect_parse_error("{\"points\": [[0, 0, 0, 0], [0, 1, 1, 1]]}", "values must increase");
  expect_parse_error("{\"points\": [[1, 0, 0, 0], [0.5, 1, 1, 1]]}",
                     "point 2 has value 0.5 after 1");
  expect_parse_error("{\"points\": [[0, 0, -0.1, 0]]}", "negative density");
}

TEST(TransferFunction, FilesNameThemselvesInTheirErrors) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("fvr_transfer_function_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good.json").string(), bad = (dir / "bad.json").string();
  std::ofstream(good) << R"({"points": [[0, 0, 0, 0], [4, 1, 0.5, 2]]})";
  std::ofstream(bad) << R"({"points": [[0, 0, 0, 0], [0, 1, 1, 1]]})";
  // A file reads as its text parses: the value halfway is halfway between the points.
  const TransferFunction tf = io::read_transfer_function(good);
  ASSERT_EQ(tf.points.size(), 2u);
  EXPECT_EQ(tf(1), (std::array<double, 3>{0.25, 0.125, 0.5}));
  // Malformed contents: a usage error naming the file and the problem.
  try {
    io::read_transfer_function(bad);
    ADD_FAILURE() << "no error for " << bad;
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("values must increase"), std::string::npos) << e.what();
  }
  // A missing file: a runtime error (not a usage error) naming it.
  const std::string missing = (dir / "missing.json").string();
  try {
    io::read_transfer_function(missing);
    ADD_FAILURE() << "no error for " << missing;
  } catch (const UsageError& e) {
    ADD_FAILURE() << "a usage error for a missing file: " << e.what();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}
