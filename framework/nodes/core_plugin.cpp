// Plugin "core": the framework's own node types. Each registers itself with
// TOPSPIN_REGISTER_NODE in its own file: core_nodes.cpp (relay, ticker, delay, counter, null
// sink, synchroniser), recorder.cpp, replay.cpp, csv_sink.cpp.
#include "topspin/plugin.h"

TOPSPIN_PLUGIN("core", TOPSPIN_VERSION_STRING) {}
