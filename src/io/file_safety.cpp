// File safety: the files a volume consists of, the process-wide registry of inputs that no
// output may overwrite, and the atomic write (a temporary file in the destination's folder,
// renamed into place) that every writer uses.
#include <stdlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"

namespace fvr::io {

namespace fs = std::filesystem;

namespace {

std::mutex inputs_mutex;
std::vector<fs::path> protected_inputs;

// Data files named by a detached header's field value: "NAME", "LIST" (names on the lines
// that follow) or "PATTERN FIRST LAST STEP" (printf-style numbered files).
void detached_files(const fs::path& dir, const std::string& value, std::istream& rest,
                    std::vector<std::string>& out) {
  std::istringstream fields(value);
  std::string name;
  fields >> name;
  if (name.empty()) return;
  if (name == "LIST") {
    std::string line;
    while (std::getline(rest, line))
      if (!line.empty() && line.find_first_not_of(" \t\r") != std::string::npos)
        out.push_back((dir / line.substr(0, line.find_last_not_of(" \t\r") + 1)).string());
    return;
  }
  long first = 0, last = 0, step = 0;
  if (name.find('%') != std::string::npos && (fields >> first >> last >> step) && step != 0) {
    for (long i = first; step > 0 ? i <= last : i >= last; i += step) {
      if (out.size() > 100000) break;
      char buf[4096];
      std::snprintf(buf, sizeof buf, name.c_str(), static_cast<int>(i));
      out.push_back((dir / buf).string());
    }
    return;
  }
  out.push_back((dir / name).string());
}

}  // namespace

std::vector<std::string> volume_files(const std::string& path) {
  std::vector<std::string> files;
  std::error_code ec;
  const fs::path p(path);
  if (fs::is_directory(p, ec)) {
    for (const auto& entry : fs::directory_iterator(p, ec))
      if (entry.is_regular_file(ec)) files.push_back(entry.path().string());
    return files;
  }
  if (!fs::exists(p, ec)) return files;
  files.push_back(path);
  const fs::path dir = p.parent_path();
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".nhdr" || ext == ".mhd" || ext == ".mha" || ext == ".nrrd") {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
      if (line.empty() || line == "\r") break;  // the end of a NRRD header
      const bool nrrd = line.rfind("data file:", 0) == 0 || line.rfind("datafile:", 0) == 0;
      const bool meta = line.rfind("ElementDataFile", 0) == 0;
      if (!nrrd && !meta) continue;
      const std::string value = line.substr(line.find(nrrd ? ':' : '=') + 1);
      if (meta && value.find("LOCAL") != std::string::npos) break;
      detached_files(dir, value, in, files);
      break;
    }
  } else if (ext == ".hdr") {
    files.push_back((dir / (p.stem().string() + ".img")).string());
  }
  std::vector<std::string> existing;
  for (const auto& f : files)
    if (fs::exists(f, ec)) existing.push_back(f);
  return existing;
}

void protect_inputs(const std::vector<std::string>& files) {
  std::lock_guard lock(inputs_mutex);
  for (const auto& f : files) protected_inputs.emplace_back(f);
}

void check_not_an_input(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;
  std::lock_guard lock(inputs_mutex);
  for (const auto& input : protected_inputs)
    if (fs::equivalent(path, input, ec))
      throw UsageError("refusing to write '" + path + "': it is the input '" + input.string() +
                       "'");
}

void write_atomically(const std::string& path,
                      const std::function<void(const std::string&)>& write) {
  // Step 1: a unique temporary folder beside the destination.
  const fs::path dest(path);
  const fs::path dir = dest.parent_path().empty() ? fs::path(".") : dest.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error("cannot write '" + path + "': folder '" + dir.string() + "' does not exist");
  if (dest.filename().empty() || fs::is_directory(dest, ec))
    throw Error("cannot write '" + path + "': it names a folder, not a file");
  std::string tmpl = (dir / ".fvr-tmp-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) throw Error("cannot write '" + path + "': " + std::strerror(errno));
  const fs::path tmpdir(tmpl);
  const fs::path main_tmp = tmpdir / dest.filename();
  try {
    // Step 2: the writer puts its file(s) there.
    write(main_tmp.string());
    if (!fs::exists(main_tmp))
      throw Error("cannot write '" + path + "': the writer produced no file");
    // Step 3: move companions (detached data files) first, the main file last.
    std::vector<fs::path> created;
    for (const auto& entry : fs::directory_iterator(tmpdir))
      if (entry.path() != main_tmp) created.push_back(entry.path());
    created.push_back(main_tmp);
    for (const auto& file : created) check_not_an_input((dir / file.filename()).string());
    for (const auto& file : created) {
      fs::rename(file, dir / file.filename(), ec);
      if (ec) throw Error("cannot write '" + path + "': " + ec.message());
    }
    fs::remove(tmpdir, ec);
  } catch (...) {
    fs::remove_all(tmpdir, ec);
    throw;
  }
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read '" + path + "': no such file or not readable");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error("cannot read '" + path + "'");
  return text.str();
}

void write_text_file(const std::string& path, const std::string& text) {
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw Error("cannot write '" + path + "'");
  });
}

}  // namespace fvr::io
