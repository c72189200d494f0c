// The filter-performance study (tools/filter_report) against the table docs/filters.md shows.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <string>

#include "cli_support.h"

namespace {

using Result = fvr::testing::CommandResult;
class FilterReport : public fvr::testing::CliTest {};

TEST_F(FilterReport, ReproducesTheDocs) {
  // docs/filters.md is the output of filter_report: rerun its m = 2, 3 rows.
  const Result r = run_program(FVR_FILTER_REPORT, "--quick -o " + path("report.md"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = [](const std::string& file) {
    std::map<std::string, double> m;
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
      const bool row =
          line.find("| yes |") != std::string::npos || line.find("| no |") != std::string::npos;
      if (line.rfind("| ", 0) != 0 || !row) continue;
      const auto last = line.rfind('|', line.size() - 2);
      const auto prev = line.rfind('|', last - 1);
      m[line.substr(0, prev)] = std::stod(line.substr(prev + 1, last - prev - 1));
    }
    return m;
  };
  const auto fresh = rows(path("report.md")),
             docs = rows(std::string(FVR_SOURCE_DIR) + "/docs/filters.md");
  ASSERT_GE(fresh.size(), 40u);
  for (const auto& [key, value] : fresh) {
    ASSERT_TRUE(docs.count(key)) << key;
    EXPECT_NEAR(value, docs.at(key), 0.03 * docs.at(key)) << key;
  }
}

TEST_F(FilterReport, DrawsADesignedFilter) {
  // The curves of a filter file: taps K(u) on [-m/2, m/2], then the spatial response, 1 at 0.
  ASSERT_EQ(
      run("filter design --method hamming-sinc --width 4 --pad 1 -o " + path("f.json")).status, 0);
  const Result r =
      run_program(FVR_FILTER_REPORT, "--filter " + path("f.json") + " --data " + path("f.dat"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(path("f.dat"));
  std::string line;
  int block = 0, rows = 0;
  double first_u = 0, last_u = 0, response0 = 0;
  bool first = true;
  while (std::getline(in, line)) {
    if (line.empty()) {
      if (rows > 0) ++block, first = true;
      rows = 0;
      continue;
    }
    if (line[0] == '#') continue;
    const double x = std::stod(line), y = std::stod(line.substr(line.find(' ')));
    if (block == 0) (first ? first_u : last_u) = x;
    if (block == 1 && first) response0 = y;
    first = false;
    ++rows;
  }
  EXPECT_EQ(first_u, -2);
  EXPECT_EQ(last_u, 2);
  EXPECT_NEAR(response0, 1, 1e-12);
  EXPECT_EQ(run_program(FVR_FILTER_REPORT, "--bogus").status, 2);
  EXPECT_EQ(
      run_program(FVR_FILTER_REPORT, "--filter " + path("none.json") + " --data " + path("g.dat"))
          .status,
      1);
}

}  // namespace
