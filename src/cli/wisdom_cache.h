// The FFTW wisdom cache of the command line: the plans `--plan measure` measured, kept in
// $FVR_CACHE_DIR, else $XDG_CACHE_HOME/fvr, else $HOME/.cache/fvr (files fftwf.wisdom and
// fftw.wisdom), so that a later run of the same size plans from them at once.
#pragma once

#include <filesystem>

namespace fvr::cli {

// The cache folder (empty when none can be named).
std::filesystem::path wisdom_cache_dir();

// Imports the cache's wisdom if there is any. A file that is not FFTW wisdom is ignored with a
// warning on stderr (the next save replaces it); nothing here fails a command.
void load_wisdom();

// When this process measured plans: merges the cache's current wisdom (another process may
// have saved since) with this process's and writes both files whole (a temporary file renamed
// over the old one, so a reader never sees half a file). A failure is a warning.
void save_wisdom();

}  // namespace fvr::cli
