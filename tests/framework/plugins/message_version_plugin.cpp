// A plugin whose node publishes "test.Shared", a message type that two builds of this file
// define differently (MESSAGE_VERSION 1 or 2): what happens when a plugin was built against an
// older copy of a message header than another plugin that uses the same type.
#include <cstdint>
#include <string_view>

#include "topspin/plugin.h"

namespace {
struct Shared {
  static constexpr std::string_view kTypeName = "test.Shared";
  double value = 0.0;
#if MESSAGE_VERSION >= 2
  std::int64_t count = 0;
#endif
  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v("value", s.value);
#if MESSAGE_VERSION >= 2
    v("count", s.count);
#endif
  }
};

class Source final : public topspin::Node {
 public:
  static constexpr topspin::Output<Shared> kOut{"out", "one message"};
  static topspin::NodeSpec spec() {
    return topspin::NodeSpec(PLUGIN_NAME "/Source", "publishes test.Shared").output(kOut);
  }
  void configure(topspin::NodeContext&) override {}
};
}  // namespace

TOPSPIN_PLUGIN(PLUGIN_NAME, "1.0.0") { registry.add_node<Source>(); }
