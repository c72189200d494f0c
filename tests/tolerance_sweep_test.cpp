// Every row of the accuracy table (src/core/resample/accuracy.cpp, docs/accuracy.md) meets the
// error it promises on the band-limited blob cases against their closed-form projections. The rows
// are found from the outside: each tolerance picks the cheapest row whose error is within it, so
// the smallest tolerance that still picks a row is that row's error; it is located by
// bisection between the tolerances where the choice changes, and the blobs rendered with it.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "blob_cases.h"
#include "fvr/error.h"
#include "fvr/spectrum.h"

using namespace fvr;

namespace {

bool same_row(const Settings& a, const Settings& b) {
  return a.kernel == b.kernel && a.width == b.width && a.oversampling == b.oversampling &&
         a.precision == b.precision;
}

Settings chosen(double tolerance) {
  SpectrumOptions opt;
  opt.tolerance = tolerance;
  return choose_settings(opt);
}

struct Row {
  Settings settings;
  double error;  // the smallest tolerance that picks it (to 1e-4 relative, rounded up)
};

// The rows between `hi` (loosest) and the finest tolerance the table accepts.
std::vector<Row> table_rows(double hi) {
  std::vector<Row> rows;
  double t = hi;
  Settings current = chosen(t);
  while (true) {
    // Bisect (in log) for the smallest tolerance that still picks `current`
    double lo = t / 1e3, up = t;
    bool accepted_lo = true;
    try {
      (void)chosen(lo);
    } catch (const UsageError&) {
      accepted_lo = false;
    }
    if (accepted_lo && same_row(chosen(lo), current)) {
      ADD_FAILURE() << "no row change within three decades below " << t;
      break;
    }
    while (up / lo > 1 + 1e-4) {
      const double mid = std::sqrt(lo * up);
      bool picks = false;
      try {
        picks = same_row(chosen(mid), current);
      } catch (const UsageError&) {
        picks = false;
      }
      (picks ? up : lo) = mid;
    }
    rows.push_back({current, up});
    try {
      t = lo;
      current = chosen(t);
    } catch (const UsageError&) {
      break;  // below the finest row
    }
  }
  return rows;
}

}  // namespace

TEST(ToleranceSweep, EveryRowMeetsItsErrorOnTheBlobs) {
  const std::vector<Row> rows = table_rows(0.1);
  ASSERT_GE(rows.size(), 5u);
  auto cases = cases::blob_cases();
#ifdef __SANITIZE_ADDRESS__
  cases.resize(1);  // the sanitizer build: the first case, every row
#endif
  double last_error = 1;
  for (const Row& row : rows) {
    SpectrumOptions opt;
    opt.tolerance = row.error;
    ASSERT_TRUE(same_row(choose_settings(opt), row.settings));
    const double e = cases::worst_blob_error(cases, opt);
    EXPECT_LE(e, row.error) << "width " << row.settings.width << " padding "
                            << row.settings.oversampling << " "
                            << to_string(row.settings.precision);
    EXPECT_LT(row.error, last_error);  // rows in order of accuracy
    last_error = row.error;
    std::ostringstream name, value;
    name << "w" << row.settings.width << "_pad" << row.settings.oversampling << "_"
         << to_string(row.settings.precision);
    value << e << " <= " << row.error;
    RecordProperty(name.str(), value.str());
  }
}

TEST(ToleranceSweep, LevelsOfTheTableMeetThemselves) {
  // The tolerances docs/accuracy.md lists: each met on the blobs with its own value
  auto cases = cases::blob_cases();
#ifdef __SANITIZE_ADDRESS__
  cases.resize(1);
#endif
  for (double tol : {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 3e-7}) {
    SpectrumOptions opt;
    opt.tolerance = tol;
    EXPECT_LE(cases::worst_blob_error(cases, opt), tol) << "tolerance " << tol;
  }
}
