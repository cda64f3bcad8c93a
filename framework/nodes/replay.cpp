// core/Replay: plays an MCAP recording into a graph.
//
//   outputs   one per recorded topic (dynamic ports): port name = the topic ("est.state"),
//             port type = the recorded port type (channel metadata "topspin.type", else the
//             schema name)
//   params    file (path, must exist), topics (texts, default all), start_offset (s),
//             speed (> 0), keep_stamps (bool)
//
// Each message is published with ctx.call_at at the run time the recorder received it (its
// log_time less the manifest's start time), taken relative to the recording's first message and
// shifted to `start_offset` (or, with keep_stamps, at the recorded run time itself), with its
// stamp (the payload's "stamp") moved by the same shift, so the graph's clock decides how fast:
// virtual time replays deterministically and as fast as possible, real time at `speed` times the
// recorded pace. Files without a run start time (other writers) use log_time as the time base,
// and a payload without "stamp" is stamped with its log_time. Messages are decoded at
// configure() (through the MessageRegistry, so the plugins defining the recorded types must be
// loaded); a file that does not decode fails there, before the run starts. A recording cut short
// by SIGKILL replays up to its last flushed chunk, with a warning. The selected topics that have
// an edge are held in memory during the run; unconnected ones are not read.
#include <algorithm>
#include <cmath>
#include <set>

#include "topspin/plugin.h"
#include "topspin/mcap.h"

namespace topspin::core {
namespace {

struct Topic {
  std::string port_type;
  std::uint64_t messages = 0;
};

// Recorded topics and their port types; throws std::invalid_argument for an unreadable file or
// a topic recorded with two different types.
std::map<std::string, Topic> recorded_topics(McapReader& reader, const std::string& file) {
  if (reader.status() == McapReadStatus::kNotMcap)
    throw std::invalid_argument("'file': '" + file + "' is " + reader.status_text());
  std::map<std::string, Topic> topics;
  for (const auto& [id, ch] : reader.channels()) {
    const std::string type = reader.port_type_of(ch);
    if (type.empty())
      throw std::invalid_argument("'file': '" + file + "': topic '" + ch.topic + "' has no schema and no topspin.type");
    auto [it, inserted] = topics.emplace(ch.topic, Topic{type, 0});
    if (!inserted && it->second.port_type != type)
      throw std::invalid_argument("'file': '" + file + "': topic '" + ch.topic + "' is recorded with two types, '" +
                                  it->second.port_type + "' and '" + type + "'");
  }
  if (const auto& stats = reader.statistics()) {
    for (const auto& [id, n] : stats->channel_message_counts) {
      auto ch = reader.channels().find(id);
      if (ch != reader.channels().end()) topics[ch->second.topic].messages += n;
    }
  }
  return topics;
}

// The log_time of run time 0: the manifest's start time in files whose log_time is the
// reception time (core/Recorder), else 0 (log_time itself is the time base).
std::uint64_t run_time_origin(const McapReader& reader) {
  const McapMetadata* m = reader.find_metadata(mcap::kManifestMetadataName);
  if (m == nullptr) return 0;
  auto kind = m->entries.find(std::string(mcap::kLogTimeKey));
  auto start = m->entries.find(std::string(mcap::kStartTimeKey));
  if (kind == m->entries.end() || kind->second != mcap::kLogTimeReception || start == m->entries.end()) return 0;
  try {
    std::size_t used = 0;
    const unsigned long long v = std::stoull(start->second, &used);
    if (used == start->second.size()) return v;
  } catch (const std::exception&) {
  }
  return 0;
}

std::set<std::string> selected_topics(const std::map<std::string, Topic>& topics,
                                      const std::vector<std::string>& wanted, const std::string& file) {
  std::set<std::string> out;
  if (wanted.empty()) {
    for (const auto& [name, t] : topics) out.insert(name);
    return out;
  }
  for (const auto& w : wanted) {
    if (!topics.count(w)) {
      std::string list;
      for (const auto& [name, t] : topics) list += (list.empty() ? "" : ", ") + name;
      throw std::invalid_argument("'topics': '" + w + "' is not recorded in '" + file + "' (recorded: " +
                                  (list.empty() ? "none" : list) + ")");
    }
    out.insert(w);
  }
  return out;
}

class Replay final : public Node {
 public:
  static NodeSpec spec() {
    return NodeSpec("core/Replay", "Plays an MCAP recording into the graph, one output per recorded topic.")
        .param(ParamSpec::path("file").required().must_exist().doc("MCAP recording to play."))
        .param(ParamSpec::texts("topics", {}).doc(
            "Topics to play (\"est.state\"); empty: every recorded topic. Each becomes an output port."))
        .param(ParamSpec::real("start_offset", 0.0).unit("s").min(0).doc(
            "Run time at which the recording's first message is published."))
        .param(ParamSpec::real("speed", 1.0).positive().doc(
            "Playback rate: 2 plays twice as fast (stamps keep the recorded spacing). Matters in real time."))
        .param(ParamSpec::boolean("keep_stamps", false).doc(
            "Publish every message with its recorded stamp, at that time (start_offset is ignored)."))
        .dynamic_ports([](const Params& params, NodeSpec& spec) {
          const std::string& file = params.text("file");
          McapReader reader = McapReader::open(file);
          const auto topics = recorded_topics(reader, file);
          for (const auto& name : selected_topics(topics, params.texts("topics"), file)) {
            const Topic& t = topics.at(name);
            spec.add_output(PortSpec{name, t.port_type,
                                     "Recorded topic '" + name + "' (" + std::to_string(t.messages) + " messages)."});
          }
        })
        .doc("Reads a recording written by core/Recorder (or any MCAP file with JSON messages whose schema "
             "names are registered topspin message types) and publishes its messages at their recorded times. "
             "See docs/recording.md.");
  }

  void configure(NodeContext& ctx) override {
    const Params& p = ctx.params();
    const std::string& file = p.text("file");
    McapReader reader = McapReader::open(file);
    const auto topics = recorded_topics(reader, file);
    // Topics whose port has no edge are not loaded (nobody would receive them).
    std::set<std::string> selected;
    for (const auto& t : selected_topics(topics, p.texts("topics"), file))
      if (ctx.connected(t)) selected.insert(t);
    if (reader.status() != McapReadStatus::kComplete)
      ctx.log().warn("recording '{}' is {}; replaying what could be read", file, reader.status_text());
    truncated_ = reader.status() == McapReadStatus::kTruncated;

    struct Raw {
      std::int64_t received;
      std::size_t order;
      Packet packet;
      const std::string* port;
    };
    const std::uint64_t origin = run_time_origin(reader);
    std::vector<Raw> raw;
    std::size_t order = 0;
    reader.for_each_message([&](const McapMessage& m) {
      const McapChannel& ch = reader.channels().at(m.channel_id);
      auto sel = selected.find(ch.topic);
      if (sel == selected.end()) return;
      Packet packet = reader.decode(m);
      // Received at this run time of the recorded run (log_time - origin, in int64 ns).
      const std::int64_t received = static_cast<std::int64_t>(m.log_time - origin);
      if (origin != 0 && m.log_time < origin)
        throw std::invalid_argument("'file': '" + file + "': topic '" + ch.topic + "', message " +
                                    std::to_string(m.sequence) + " was logged before the run's start time");
      raw.push_back(Raw{received, order++, std::move(packet), &*sel});
    });
    std::stable_sort(raw.begin(), raw.end(), [](const Raw& a, const Raw& b) { return a.received < b.received; });

    const bool keep = p.boolean("keep_stamps");
    const double speed = p.real("speed");
    const std::int64_t offset = Duration::seconds(p.real("start_offset")).ns;
    const std::int64_t first = raw.empty() ? 0 : raw.front().received;
    items_.reserve(raw.size());
    for (auto& r : raw) {
      const std::int64_t since_first = r.received - first;
      const std::int64_t base = keep ? first : offset;
      const std::int64_t scaled =
          speed == 1.0 ? since_first : static_cast<std::int64_t>(std::llround(static_cast<double>(since_first) / speed));
      Item item;
      item.at = Time{base + scaled};
      item.port = *r.port;
      item.packet = std::move(r.packet);
      if (!keep) item.packet.stamp = Time{item.packet.stamp.ns - first + offset};
      items_.push_back(std::move(item));
    }
    ctx.log().info("replaying {} messages on {} topics from '{}'", items_.size(), selected.size(), file);
  }

  void start(NodeContext& ctx) override {
    if (items_.empty()) {
      ctx.finish();
      return;
    }
    ctx.call_at(items_.front().at, [this, &ctx] { step(ctx); });
  }

  void stop(NodeContext& ctx) override {
    ctx.report("messages", published_);
    ctx.report("truncated", truncated_);
  }

 private:
  struct Item {
    Time at;
    std::string port;
    Packet packet;
  };

  void step(NodeContext& ctx) {
    const Time t = items_[next_].at;
    while (next_ < items_.size() && items_[next_].at <= t) {
      Item& item = items_[next_++];
      ctx.publish_packet(item.port, std::move(item.packet));
      ++published_;
    }
    if (next_ < items_.size()) {
      ctx.call_at(items_[next_].at, [this, &ctx] { step(ctx); });
    } else {
      items_.clear();
      items_.shrink_to_fit();
      ctx.finish();
    }
  }

  std::vector<Item> items_;
  std::size_t next_ = 0;
  std::uint64_t published_ = 0;
  bool truncated_ = false;
};

TOPSPIN_REGISTER_NODE(Replay);

}  // namespace

}  // namespace topspin::core
