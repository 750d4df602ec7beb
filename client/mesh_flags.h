#pragma once
// Flags shared by `info` and `convert`: input limits and the repair policy,
// with the same names and defaults as `remesh`.
#include <string>

#include "client/cli.h"
#include "core/mesh/validate.h"

namespace wq::cli {

void add_mesh_limit_flags(Args& args);
ReadOptions read_options_from_flags(const Args& args, const std::string& command);

// False (after a message on stderr) when the input cannot be opened: the
// caller exits 66 before any parsing.
bool input_readable(const std::string& path);

}  // namespace wq::cli
