// The FFTW wisdom cache of the command line: the plans `--plan measure` measured, kept in
// $FVR_CACHE_DIR, else $XDG_CACHE_HOME/fvr, else $HOME/.cache/fvr (files fftwf.wisdom and
// fftw.wisdom), so that a later run of the same size plans from them at once.
#pragma once

#include <filesystem>

namespace fvr::cli {

// The cache folder (empty when none can be named).
std::filesystem::path wisdom_cache_dir();

// Imports the cache's wisdom if there is any. A file this FFTW cannot read is ignored (the
// plans are then estimated; the next save replaces it with a warning); nothing here fails a
// command.
void load_wisdom();

// When this process measured plans: under a lock on the cache folder, merges the cache's
// current wisdom (another process may have saved since) with this process's and writes both
// files whole (a temporary file of its own, flushed, renamed over the old one, so a reader
// never sees half a file). A failure is a warning.
void save_wisdom();

// Saves on leaving its scope, whether the command succeeded or failed (measured plans are not
// lost to an error after them).
struct SaveWisdomOnExit {
  SaveWisdomOnExit() = default;
  SaveWisdomOnExit(const SaveWisdomOnExit&) = delete;
  SaveWisdomOnExit& operator=(const SaveWisdomOnExit&) = delete;
  ~SaveWisdomOnExit() {
    try {
      save_wisdom();
    } catch (...) {  // a cache is never worth a failed command
    }
  }
};

}  // namespace fvr::cli
