#include "wisdom_cache.h"

#include <fcntl.h>
#include <sys/file.h>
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
// Larger files are not read (a cache grows by a few KiB per size measured)
constexpr std::uintmax_t kMaxWisdomBytes = 16u << 20;

std::string read_text(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec) || fs::file_size(p, ec) > kMaxWisdomBytes || ec) return {};
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The cache's wisdom, each file on its own; with `warn`, a file this FFTW cannot read (another
// version or build, or damaged) is named on stderr: the save about to follow replaces it.
void import_files(const fs::path& dir, bool warn) {
  for (const char* name : {kSingle, kDouble}) {
    const std::string text = read_text(dir / name);
    if (text.empty()) continue;
    FftwWisdom w;
    (name == kSingle ? w.single_precision : w.double_precision) = text;
    if (!import_fftw_wisdom(w) && warn)
      std::fprintf(stderr,
                   "fvr: warning: replacing %s: not wisdom this FFTW reads (another FFTW version "
                   "or build, or damaged)\n",
                   (dir / name).string().c_str());
  }
}

// Writes `text` to a fresh temporary file beside `target` (a name no other writer can hold),
// flushed to disk, then renamed over `target`.
bool write_whole(const fs::path& target, const std::string& text) {
  std::string tmp = target.string() + ".tmp.XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) return false;
  bool ok = true;
  for (std::size_t done = 0; ok && done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ok = ::fsync(fd) == 0 && ok;
  ok = ::close(fd) == 0 && ok;
  std::error_code ec;
  if (ok) fs::rename(tmp, target, ec);
  if (!ok || ec) fs::remove(tmp, ec);
  return ok && !ec;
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
  if (!dir.empty()) import_files(dir, false);
}

void save_wisdom() {
  if (fftw_plan_counts().measured == 0) return;
  const fs::path dir = wisdom_cache_dir();
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  // One writer at a time merges what the others saved with its own
  const int lock = ::open((dir / "lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock >= 0) ::flock(lock, LOCK_EX);
  import_files(dir, true);
  const FftwWisdom w = export_fftw_wisdom();
  const bool ok = write_whole(dir / kSingle, w.single_precision) &&
                  write_whole(dir / kDouble, w.double_precision);
  if (lock >= 0) ::close(lock);  // releases the lock
  if (!ok)
    std::fprintf(stderr, "fvr: warning: could not save the measured FFTW plans in %s\n",
                 dir.string().c_str());
}

}  // namespace fvr::cli
