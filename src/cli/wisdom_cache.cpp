#include "wisdom_cache.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>

#include "fvr/spectrum.h"

namespace fvr::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kSingle = "fftwf.wisdom";
constexpr const char* kDouble = "fftw.wisdom";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The cache's wisdom, each file checked on its own; a file that is not wisdom: a warning.
void import_files(const fs::path& dir, bool warn) {
  for (const char* name : {kSingle, kDouble}) {
    const std::string text = read_text(dir / name);
    if (text.empty()) continue;
    FftwWisdom w;
    (name == kSingle ? w.single_precision : w.double_precision) = text;
    if (!import_fftw_wisdom(w) && warn)
      std::fprintf(stderr, "fvr: warning: ignoring %s: it is not FFTW wisdom\n",
                   (dir / name).string().c_str());
  }
}

bool write_whole(const fs::path& target, const std::string& text) {
  const fs::path tmp = target.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) fs::remove(tmp, ec);
  return !ec;
}

}  // namespace

fs::path wisdom_cache_dir() {
  if (const char* d = std::getenv("FVR_CACHE_DIR"); d && *d) return fs::path(d);
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return fs::path(d) / "fvr";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "fvr";
  return {};
}

void load_wisdom() {
  const fs::path dir = wisdom_cache_dir();
  if (!dir.empty()) import_files(dir, true);
}

void save_wisdom() {
  if (fftw_plan_counts().measured == 0) return;
  const fs::path dir = wisdom_cache_dir();
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  import_files(dir, false);  // what another process saved meanwhile
  const FftwWisdom w = export_fftw_wisdom();
  const bool ok = write_whole(dir / kSingle, w.single_precision) &&
                  write_whole(dir / kDouble, w.double_precision);
  if (!ok)
    std::fprintf(stderr, "fvr: warning: could not save the measured FFTW plans in %s\n",
                 dir.string().c_str());
}

}  // namespace fvr::cli
