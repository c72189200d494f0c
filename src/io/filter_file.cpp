#include "fvr/io/filter_file.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "fvr/error.h"
#include "fvr/filter_design.h"
#include "fvr/io/volume_io.h"

namespace fvr::io {

Kernel write_filter_file(const FilterDesignRequest& r, const std::string& path) {
  if (r.method != "pocs" && r.method != "hamming-sinc")
    throw UsageError("unknown filter method '" + r.method + "' (pocs or hamming-sinc)");
  if (!(r.pad >= 0) || !std::isfinite(r.pad)) throw UsageError("padding must be 0 or more");
  const double sigma = 1 + r.pad;
  nlohmann::json j;
  Kernel kernel(KernelType::hamming_sinc, r.width, sigma);
  if (r.method == "pocs") {
    const PocsDesign d = design_pocs(r.width, sigma, r.iterations);
    kernel = Kernel::from_cosines(r.width, sigma, d.period, d.cosines);
    j["iterations"] = d.iterations;
    j["residuals"] = d.residuals;
    j["period"] = d.period;
    j["cosines"] = d.cosines;
  }
  j["method"] = r.method;
  j["width"] = r.width;
  j["padding"] = r.pad;
  nlohmann::json taps = nlohmann::json::array(), response = nlohmann::json::array(),
                 premultiply = nlohmann::json::array();
  for (int i = 0; i <= 16 * r.width; ++i) {
    const double u = -0.5 * r.width + i / 16.0;
    taps.push_back({u, kernel(u)});
  }
  const double peak = kernel.spatial(0);
  for (int i = 0; i <= 128; ++i) response.push_back({i / 128.0, kernel.spatial(i / 128.0) / peak});
  for (int i = 0; i <= 64; ++i) {
    const double x = 0.5 / sigma * i / 64.0;
    premultiply.push_back({x, peak / kernel.spatial(x)});
  }
  j["taps"] = taps;
  j["spatial_response"] = response;
  j["premultiplication"] = premultiply;
  const std::string text = j.dump(1) + "\n";
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw Error("cannot write '" + path + "'");
  });
  return kernel;
}

std::pair<Kernel, double> read_filter_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read '" + path + "': no such file or directory");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception&) {
    throw UsageError("'" + path + "' is not a filter file (not JSON)");
  }
  try {
    const std::string method = j.at("method").get<std::string>();
    const int width = j.at("width").get<int>();
    const double sigma = 1 + j.at("padding").get<double>();
    if (method == "pocs")
      return {Kernel::from_cosines(width, sigma, j.at("period").get<double>(),
                                   j.at("cosines").get<std::vector<double>>()),
              sigma};
    if (method == "hamming-sinc") return {Kernel(KernelType::hamming_sinc, width, sigma), sigma};
    throw UsageError("'" + path + "': unknown filter method '" + method + "'");
  } catch (const nlohmann::json::exception& e) {
    throw UsageError("'" + path + "' is not a filter file (" + std::string(e.what()) + ")");
  }
}

}  // namespace fvr::io
