// `topspin mcap info|cat`: quick looks into MCAP files (mcap_command.cpp).
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace topspin::cli {
// args: what follows "mcap" on the command line. Returns the exit code.
int run_mcap_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
}  // namespace topspin::cli
