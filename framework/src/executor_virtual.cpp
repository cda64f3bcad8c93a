// The virtual-time executor: a single-threaded discrete-event scheduler.
//
// Every event (a message delivery, a timer tick, a one-shot call) has a time and a sequence
// number taken when it was scheduled; events run in (time, sequence) order. Events due at the
// current time wait in a FIFO (they always come after the heap's events of the same time, which
// were scheduled earlier), later ones in a binary heap. Nothing depends on wall-clock time or
// thread scheduling, so a run is reproducible bit for bit.
#include <algorithm>

#include "runtime_internal.h"

namespace topspin::detail {
namespace {

class VirtualExecutor final : public Executor {
 public:
  explicit VirtualExecutor(RunShared& shared) : shared_(shared) {}

  Time now() const override { return now_; }
  bool realtime() const override { return false; }

  void publish(NodeRuntime&, OutputRuntime& out, Packet&& packet) override {
    const std::size_t n = out.edges.size();
    for (std::size_t i = 0; i < n; ++i) {
      EdgeRuntime* edge = out.edges[i];
      Event e;
      e.t = now_ + edge->def->delay;
      e.kind = Kind::kDeliver;
      e.edge = edge;
      e.packet = (i + 1 == n) ? std::move(packet) : packet;
      schedule(std::move(e));
    }
  }

  void timer_added(NodeRuntime& node, std::size_t index) override {
    if (!running_) return;  // timers added in configure() are scheduled by run()
    schedule_timer(node, index, now_ + node.timers[index].phase);
  }

  void call_at(NodeRuntime& node, Time t, std::function<void()> fn) override {
    Event e;
    e.t = std::max(t, now_);
    e.kind = Kind::kCall;
    e.node = &node;
    e.index = store_call(std::move(fn));
    schedule(std::move(e));
  }

  void node_finished(NodeRuntime&) override {}  // its events are skipped when they come due
  void stop_requested() override {}             // the loop checks shared_.stop

  void run(std::vector<std::unique_ptr<NodeRuntime>>& nodes, std::optional<Duration> duration) override {
    const Time end = duration ? Time{} + *duration : Time::max();
    running_ = true;
    for (auto& n : nodes)
      for (std::size_t i = 0; i < n->timers.size(); ++i) schedule_timer(*n, i, Time{} + n->timers[i].phase);
    start_nodes(nodes, shared_);
    const std::atomic<bool>* cancel = shared_.options->cancel;
    std::uint64_t iterations = 0;
    while (!shared_.stop.load(std::memory_order_relaxed)) {
      if (cancel && (++iterations & 1023) == 0 && cancel->load(std::memory_order_relaxed)) {
        shared_.stop_with("interrupted", RunStatus::kInterrupted);
        break;
      }
      Event e;
      if (!fifo_.empty() && (heap_.empty() || heap_.front().t > now_)) {
        e = std::move(fifo_.front());
        fifo_.pop_front();
      } else if (!heap_.empty()) {
        if (heap_.front().t > end) {
          now_ = end;
          shared_.stop_with("duration reached");
          break;
        }
        std::pop_heap(heap_.begin(), heap_.end(), Later{});
        e = std::move(heap_.back());
        heap_.pop_back();
        now_ = e.t;
      } else {
        break;  // nothing left to do
      }
      dispatch(e);
    }
    stop_nodes(nodes);
    running_ = false;
  }

 private:
  enum class Kind : std::uint8_t { kDeliver, kTimer, kCall };
  struct Event {
    Time t;
    std::uint64_t seq = 0;
    Kind kind = Kind::kDeliver;
    EdgeRuntime* edge = nullptr;
    NodeRuntime* node = nullptr;
    std::size_t index = 0;
    Packet packet;
  };
  struct Later {
    bool operator()(const Event& a, const Event& b) const { return a.t != b.t ? a.t > b.t : a.seq > b.seq; }
  };

  void schedule(Event&& e) {
    e.seq = next_seq_++;
    if (e.t == now_ && running_) {
      fifo_.push_back(std::move(e));
    } else {
      heap_.push_back(std::move(e));
      std::push_heap(heap_.begin(), heap_.end(), Later{});
    }
  }

  void schedule_timer(NodeRuntime& node, std::size_t index, Time t) {
    Event e;
    e.t = t;
    e.kind = Kind::kTimer;
    e.node = &node;
    e.index = index;
    schedule(std::move(e));
  }

  std::size_t store_call(std::function<void()> fn) {
    if (!free_calls_.empty()) {
      const std::size_t i = free_calls_.back();
      free_calls_.pop_back();
      calls_[i] = std::move(fn);
      return i;
    }
    calls_.push_back(std::move(fn));
    return calls_.size() - 1;
  }

  void dispatch(Event& e) {
    switch (e.kind) {
      case Kind::kDeliver:
        e.edge->target->deliver(*e.edge, e.packet, now_);
        break;
      case Kind::kTimer: {
        NodeRuntime& n = *e.node;
        TimerRuntime& timer = n.timers[e.index];
        if (n.finished_flag || !timer.active) break;
        if (!n.invoke(timer.callback)) break;
        if (!n.finished_flag && timer.active) schedule_timer(n, e.index, e.t + timer.period);
        break;
      }
      case Kind::kCall: {
        std::function<void()> fn = std::move(calls_[e.index]);
        calls_[e.index] = nullptr;
        free_calls_.push_back(e.index);
        if (!e.node->finished_flag) e.node->invoke(fn);
        break;
      }
    }
  }

  RunShared& shared_;
  Time now_{};
  bool running_ = false;
  std::uint64_t next_seq_ = 0;
  std::vector<Event> heap_;
  std::deque<Event> fifo_;
  std::vector<std::function<void()>> calls_;
  std::vector<std::size_t> free_calls_;
};

}  // namespace

std::unique_ptr<Executor> make_virtual_executor(RunShared& shared) { return std::make_unique<VirtualExecutor>(shared); }

}  // namespace topspin::detail
