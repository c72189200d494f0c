// Strict parsing of the command line's composite values ("1,0,0", "512x384", "lo,hi").
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "fvr/error.h"
#include "fvr/filter.h"
#include "fvr/geometry.h"

namespace fvr::cli {

// Each throws fvr::UsageError naming the flag and the text when the value is malformed or
// not finite.
double parse_number(const std::string& text, const std::string& flag);
Vec3 parse_vec3(const std::string& text, const std::string& flag);
std::vector<double> parse_numbers(const std::string& text, const std::string& flag);  // "a,b,c"
std::pair<int, int> parse_size(const std::string& text, const std::string& flag);
std::pair<double, double> parse_pair(const std::string& text, const std::string& flag);

// --threads: 0 (all cores) up to 1024, else fvr::UsageError.
void check_threads(int threads);

// --filter: the frequency filter (fvr::FrequencyFilter::parse; a highboost without its cut-off
// gets `default_cut`, 0 leaving it to the renderer), fvr::UsageError naming the flag.
FrequencyFilter parse_filter(const std::string& text, double default_cut = 0);

// --depth-cue K (0 <= K <= 1) and --shade LX,LY,LZ[,AMBIENT] (each may be empty: not given),
// fvr::UsageError naming the flag.
Lighting parse_lighting(const std::string& depth_cue, const std::string& shade);

// --tolerance chooses the kernel: fvr::UsageError when --kernel is given too.
void check_kernel_choice(double tolerance, const std::string& kernel);

// The message of a core option error with the option's flag in place of its name (--pad for
// oversampling, --tilt-axis for tilt_axis, ...): the command line's one table of them.
std::string flag_message(const OptionError& e);

// The lower-case extension, ".nii.gz" counted as one.
std::string extension(const std::string& path);

}  // namespace fvr::cli
