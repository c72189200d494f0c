// Transfer function files: {"points": [[value, r, g, b], ...]} (JSON), read into the core's
// fvr::TransferFunction.
#pragma once

#include <string>

#include "fvr/colour.h"

namespace fvr::io {

// Parses {"points": [[value, r, g, b], ...]}. Throws fvr::UsageError naming what is wrong:
// not JSON, no "points" array or an empty one, a point that is not 4 finite numbers, values
// not strictly increasing, a negative density. Other keys are ignored.
TransferFunction parse_transfer_function(const std::string& json_text);

// Reads and parses a transfer function file. A missing or unreadable file is fvr::Error
// ("cannot read 'PATH': ..."), malformed contents fvr::UsageError ("'PATH': transfer
// function: ...").
TransferFunction read_transfer_function(const std::string& path);

}  // namespace fvr::io
