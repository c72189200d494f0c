// Strict parsing of the command line's composite values ("1,0,0", "512x384", "lo,hi").
#pragma once

#include <string>
#include <utility>

#include "fvr/geometry.h"
#include "fvr/image.h"

namespace fvr::cli {

// Each throws fvr::UsageError naming the flag and the text when the value is malformed or
// not finite.
double parse_number(const std::string& text, const std::string& flag);
Vec3 parse_vec3(const std::string& text, const std::string& flag);
std::pair<int, int> parse_size(const std::string& text, const std::string& flag);
std::pair<double, double> parse_pair(const std::string& text, const std::string& flag);

// Expands a numbered-output pattern with one printf-style integer field ("out_%03d.png").
// Throws fvr::UsageError if the pattern has no such field, or more than one.
std::string frame_path(const std::string& pattern, int index);

// --threads: 0 (all cores) up to 1024, else fvr::UsageError.
void check_threads(int threads);

// Throws fvr::Error when an image has NaN or infinite pixels (nothing is written then).
void check_finite(const Image& image);

bool has_frame_field(const std::string& pattern);

// The lower-case extension, ".nii.gz" counted as one.
std::string extension(const std::string& path);

}  // namespace fvr::cli
