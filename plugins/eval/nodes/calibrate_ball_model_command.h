// `topspin calibrate-ball-model` (calibrate_ball_model_command.cpp).
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace topspin::eval {

int calibrate_ball_model_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace topspin::eval
