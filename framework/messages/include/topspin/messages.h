// The core message set of topspin's table tennis plugins (SI units, table frame). The runtime
// itself does not depend on these; plugins include what they use.
#pragma once

#include "topspin/msg/ball.h"
#include "topspin/msg/labels.h"
#include "topspin/msg/robot.h"
#include "topspin/msg/vision.h"
#include "topspin/msg/world.h"
