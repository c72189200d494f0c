// STAR files: blocks of loops (labels, then rows of whitespace-separated values), parsed into
// RELION's particles and written back in its 3.1 form.
#include "fvr/io/star.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "fvr/error.h"
#include "fvr/io/volume_io.h"

namespace fvr::io {

namespace {

// One data block: its loop's labels (without the leading '_') and rows, or its single values
// (a block of "_label value" lines, kept as one row).
struct Block {
  std::string name;
  std::vector<std::string> labels;
  std::vector<std::vector<std::string>> rows;
  int line = 0;  // where it starts

  int column(const std::string& label) const {
    const auto it = std::find(labels.begin(), labels.end(), label);
    return it == labels.end() ? -1 : static_cast<int>(it - labels.begin());
  }
};

std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i >= line.size() || line[i] == '#') break;
    if (line[i] == '"' || line[i] == '\'') {  // a quoted value
      const char q = line[i];
      const std::size_t end = line.find(q, i + 1);
      out.push_back(line.substr(i + 1, end == std::string::npos ? std::string::npos : end - i - 1));
      i = end == std::string::npos ? line.size() : end + 1;
      continue;
    }
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::vector<Block> parse_blocks(const std::string& text, const std::string& where) {
  std::vector<Block> blocks;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  enum class State { none, labels, rows, values } state = State::none;
  while (std::getline(in, line)) {
    ++number;
    const std::vector<std::string> t = tokens(line);
    if (t.empty()) continue;  // blank lines end nothing: a loop runs to the next block or loop
    if (t[0].rfind("data_", 0) == 0) {
      blocks.push_back({t[0].substr(5), {}, {}, number});
      state = State::values;
      continue;
    }
    if (blocks.empty())
      throw Error(where + ", line " + std::to_string(number) + ": '" + t[0] +
                  "' before any data_ block");
    Block& b = blocks.back();
    if (t[0] == "loop_") {
      if (!b.labels.empty())
        throw Error(where + ", line " + std::to_string(number) + ": a second loop in block data_" +
                    b.name);
      state = State::labels;
      continue;
    }
    if (t[0][0] == '_') {
      if (state == State::rows)
        throw Error(where + ", line " + std::to_string(number) + ": a label after the loop's rows");
      b.labels.push_back(t[0].substr(1));
      if (state == State::values) {  // "_label value"
        if (t.size() < 2)
          throw Error(where + ", line " + std::to_string(number) + ": '" + t[0] + "' has no value");
        if (b.rows.empty()) b.rows.emplace_back();
        b.rows[0].push_back(t[1]);
      }
      continue;
    }
    if (state != State::labels && state != State::rows)
      throw Error(where + ", line " + std::to_string(number) + ": values outside a loop");
    if (t.size() != b.labels.size())
      throw Error(where + ", line " + std::to_string(number) + ": " + std::to_string(t.size()) +
                  " values for the " + std::to_string(b.labels.size()) + " columns of data_" +
                  b.name);
    b.rows.push_back(t);
    state = State::rows;
  }
  return blocks;
}

// The value of `label` in row `r` of a block as a number; `fallback` where the column is absent
// (fvr::Error where it is required and absent, or not a number).
struct Reader {
  const Block& block;
  const std::string& where;

  std::string context(std::size_t r) const {
    return where + ", data_" + block.name + " row " + std::to_string(r + 1);
  }
  bool has(const std::string& label) const { return block.column(label) >= 0; }
  const std::string& text(std::size_t r, const std::string& label) const {
    const int c = block.column(label);
    if (c < 0) throw Error(where + ", data_" + block.name + ": no column _" + label);
    return block.rows[r][static_cast<std::size_t>(c)];
  }
  double number(std::size_t r, const std::string& label) const {
    const std::string& s = text(r, label);
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
      throw Error(context(r) + ": _" + label + " is '" + s + "', not a finite number");
    return v;
  }
  double number(std::size_t r, const std::string& label, double fallback) const {
    return has(label) ? number(r, label) : fallback;
  }
  int whole(std::size_t r, const std::string& label) const {
    const double v = number(r, label);
    if (v != std::floor(v) || v < 1 || v > 1e9)
      throw Error(context(r) + ": _" + label + " is '" + text(r, label) +
                  "', not a whole number of at least 1");
    return static_cast<int>(v);
  }
};

void image_name(const Reader& rd, std::size_t r, Particle& p) {
  const std::string& s = rd.text(r, "rlnImageName");
  const std::size_t at = s.find('@');
  int index = 0;
  const auto [end, ec] =
      std::from_chars(s.data(), s.data() + (at == std::string::npos ? 0 : at), index);
  if (at == std::string::npos || at == 0 || ec != std::errc() || end != s.data() + at ||
      index < 1 || at + 1 >= s.size())
    throw Error(rd.context(r) + ": _rlnImageName is '" + s +
                "'; expected N@stack with N the image's number from 1");
  p.index = index;
  p.stack = s.substr(at + 1);
}

// rlnCtfDataArePhaseFlipped: 0 or 1 (absent: 0)
bool flipped_column(const Reader& rd, std::size_t r) {
  if (!rd.has("rlnCtfDataArePhaseFlipped")) return false;
  const double v = rd.number(r, "rlnCtfDataArePhaseFlipped");
  if (v != 0 && v != 1) throw Error(rd.context(r) + ": _rlnCtfDataArePhaseFlipped must be 0 or 1");
  return v == 1;
}

std::vector<OpticsGroup> read_optics(const Block& b, const std::string& where) {
  const Reader rd{b, where};
  std::vector<OpticsGroup> groups;
  for (std::size_t r = 0; r < b.rows.size(); ++r) {
    OpticsGroup g;
    g.number = rd.whole(r, "rlnOpticsGroup");
    if (rd.has("rlnOpticsGroupName")) g.name = rd.text(r, "rlnOpticsGroupName");
    g.pixel_size = rd.number(r, "rlnImagePixelSize");
    g.image_size = rd.whole(r, "rlnImageSize");
    g.voltage = rd.number(r, "rlnVoltage", g.voltage);
    g.spherical_aberration = rd.number(r, "rlnSphericalAberration", g.spherical_aberration);
    g.amplitude_contrast = rd.number(r, "rlnAmplitudeContrast", g.amplitude_contrast);
    g.phase_flipped = flipped_column(rd, r);
    if (!(g.pixel_size > 0)) throw Error(rd.context(r) + ": _rlnImagePixelSize must be positive");
    groups.push_back(g);
  }
  if (groups.empty()) throw Error(where + ": data_optics holds no optics group");
  for (const OpticsGroup& g : groups)
    if (g.image_size != groups[0].image_size || g.pixel_size != groups[0].pixel_size)
      throw Error(where + ": optics groups of different image or pixel sizes (" +
                  std::to_string(groups[0].image_size) + " and " + std::to_string(g.image_size) +
                  " pixels); fvr takes one box size per file");
  return groups;
}

// The 3.0 form's optics: the first particle's columns; its pixel size from the detector's
// pixel (µm) over the magnification where given.
OpticsGroup optics_30(const Reader& rd) {
  OpticsGroup g;
  g.voltage = rd.number(0, "rlnVoltage", g.voltage);
  g.spherical_aberration = rd.number(0, "rlnSphericalAberration", g.spherical_aberration);
  g.amplitude_contrast = rd.number(0, "rlnAmplitudeContrast", g.amplitude_contrast);
  g.phase_flipped = flipped_column(rd, 0);
  if (rd.has("rlnImagePixelSize")) {
    g.pixel_size = rd.number(0, "rlnImagePixelSize");
  } else if (rd.has("rlnDetectorPixelSize") && rd.has("rlnMagnification")) {
    g.pixel_size = rd.number(0, "rlnDetectorPixelSize") * 1e4 / rd.number(0, "rlnMagnification");
  }
  return g;
}

Particle read_particle(const Reader& rd, std::size_t r, bool relion31, double pixel_size) {
  Particle p;
  image_name(rd, r, p);
  p.pose.rot = rd.number(r, "rlnAngleRot");
  p.pose.tilt = rd.number(r, "rlnAngleTilt");
  p.pose.psi = rd.number(r, "rlnAnglePsi");
  if (relion31) {
    p.pose.origin_x = rd.number(r, "rlnOriginXAngst", 0);
    p.pose.origin_y = rd.number(r, "rlnOriginYAngst", 0);
    p.optics_group = rd.has("rlnOpticsGroup") ? rd.whole(r, "rlnOpticsGroup") : 1;
  } else {  // shifts in pixels
    const double ps = pixel_size > 0 ? pixel_size : 1;
    p.pose.origin_x = rd.number(r, "rlnOriginX", 0) * ps;
    p.pose.origin_y = rd.number(r, "rlnOriginY", 0) * ps;
  }
  if (rd.has("rlnDefocusU")) {
    p.ctf.present = true;
    p.ctf.defocus_u = rd.number(r, "rlnDefocusU");
    p.ctf.defocus_v = rd.number(r, "rlnDefocusV", p.ctf.defocus_u);
    p.ctf.defocus_angle = rd.number(r, "rlnDefocusAngle", 0);
    p.ctf.phase_shift = rd.number(r, "rlnPhaseShift", 0);
    p.ctf.bfactor = rd.number(r, "rlnCtfBfactor", 0);
  }
  return p;
}

}  // namespace

const OpticsGroup& ParticleList::optics_of(const Particle& p) const {
  for (const OpticsGroup& g : optics)
    if (g.number == p.optics_group) return g;
  throw Error("optics group " + std::to_string(p.optics_group) + " is not defined");
}

std::vector<Ctf> particle_ctfs(const ParticleList& list, const std::string& where) {
  std::vector<Ctf> out;
  for (std::size_t i = 0; i < list.particles.size(); ++i) {
    const Particle& p = list.particles[i];
    const std::string which = "'" + where + "', particle " + std::to_string(i + 1);
    if (!p.ctf.present) throw Error(which + ": no _rlnDefocusU for its CTF");
    const OpticsGroup& g = list.optics_of(p);
    Ctf c;
    c.enabled = true;
    c.defocus_u = p.ctf.defocus_u;
    c.defocus_v = p.ctf.defocus_v;
    c.defocus_angle = p.ctf.defocus_angle;
    c.phase_shift = p.ctf.phase_shift;
    c.bfactor = p.ctf.bfactor;
    c.voltage = g.voltage;
    c.spherical_aberration = g.spherical_aberration;
    c.amplitude_contrast = g.amplitude_contrast;
    c.phase_flipped = g.phase_flipped;
    try {
      c.check();
    } catch (const Error& e) {
      throw Error(which + ": " + e.what());
    }
    out.push_back(c);
  }
  return out;
}

ParticleList parse_particles(const std::string& text, const std::string& where) {
  const std::vector<Block> blocks = parse_blocks(text, where);
  const auto find = [&](const std::string& name) -> const Block* {
    for (const Block& b : blocks)
      if (b.name == name) return &b;
    return nullptr;
  };
  ParticleList list;
  const Block* optics = find("optics");
  const Block* particles = find("particles");
  list.relion31 = optics != nullptr;
  if (!particles) {
    if (optics || blocks.size() != 1)
      throw Error(where +
                  ": no data_particles block (RELION 3.1) or single block of particles "
                  "(3.0)");
    particles = &blocks[0];
  }
  if (particles->rows.empty()) throw Error(where + ": data_" + particles->name + " holds no rows");
  const Reader rd{*particles, where};
  if (list.relion31)
    list.optics = read_optics(*optics, where);
  else
    list.optics = {optics_30(rd)};
  for (std::size_t r = 0; r < particles->rows.size(); ++r) {
    list.particles.push_back(read_particle(rd, r, list.relion31, list.optics[0].pixel_size));
    try {
      list.optics_of(list.particles.back());
    } catch (const Error& e) {
      throw Error(rd.context(r) + ": " + e.what());
    }
  }
  return list;
}

ParticleList read_particles(const std::string& path) {
  return parse_particles(read_text_file(path), "'" + path + "'");
}

std::string format_particles(const ParticleList& list) {
  const auto num = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  std::ostringstream s;
  s << "\n# version 30001\n\ndata_optics\n\nloop_\n";
  const char* optics_labels[] = {
      "rlnOpticsGroup", "rlnOpticsGroupName", "rlnAmplitudeContrast", "rlnSphericalAberration",
      "rlnVoltage",     "rlnImagePixelSize",  "rlnImageSize",         "rlnImageDimensionality"};
  for (int i = 0; i < 8; ++i) s << "_" << optics_labels[i] << " #" << i + 1 << "\n";
  const bool flipped = std::any_of(list.optics.begin(), list.optics.end(),
                                   [](const OpticsGroup& g) { return g.phase_flipped; });
  if (flipped) s << "_rlnCtfDataArePhaseFlipped #9\n";
  for (const OpticsGroup& g : list.optics) {
    s << g.number << " " << g.name << " " << num(g.amplitude_contrast) << " "
      << num(g.spherical_aberration) << " " << num(g.voltage) << " " << num(g.pixel_size) << " "
      << g.image_size << " 2";
    if (flipped) s << " " << (g.phase_flipped ? 1 : 0);
    s << "\n";
  }
  const bool ctf =
      !list.particles.empty() && std::all_of(list.particles.begin(), list.particles.end(),
                                             [](const Particle& p) { return p.ctf.present; });
  std::vector<std::string> labels = {"rlnImageName",  "rlnAngleRot",     "rlnAngleTilt",
                                     "rlnAnglePsi",   "rlnOriginXAngst", "rlnOriginYAngst",
                                     "rlnOpticsGroup"};
  if (ctf)
    for (const char* l :
         {"rlnDefocusU", "rlnDefocusV", "rlnDefocusAngle", "rlnPhaseShift", "rlnCtfBfactor"})
      labels.push_back(l);
  s << "\n\n# version 30001\n\ndata_particles\n\nloop_\n";
  for (std::size_t i = 0; i < labels.size(); ++i) s << "_" << labels[i] << " #" << i + 1 << "\n";
  for (const Particle& p : list.particles) {
    s << p.index << "@" << p.stack << " " << num(p.pose.rot) << " " << num(p.pose.tilt) << " "
      << num(p.pose.psi) << " " << num(p.pose.origin_x) << " " << num(p.pose.origin_y) << " "
      << p.optics_group;
    if (ctf)
      s << " " << num(p.ctf.defocus_u) << " " << num(p.ctf.defocus_v) << " "
        << num(p.ctf.defocus_angle) << " " << num(p.ctf.phase_shift) << " " << num(p.ctf.bfactor);
    s << "\n";
  }
  s << "\n";
  return s.str();
}

void write_particles(const ParticleList& list, const std::string& path) {
  write_text_file(path, format_particles(list));
}

bool is_star_file(const std::string& path) {
  if (path.size() < 5) return false;
  std::string ext = path.substr(path.size() - 5);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".star";
}

}  // namespace fvr::io
