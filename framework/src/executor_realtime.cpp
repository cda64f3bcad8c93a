// The real-time executor: nodes run concurrently on a pool of worker threads.
//
// Each node is an actor. Its pending work is the bounded queues of its input edges plus a list
// of due timer ticks and calls. A node is in one of four states: idle, scheduled (in a ready
// queue), running, or running-with-new-work; the transitions are lock-free CAS operations, and
// only the thread that moved a node to "running" executes its callbacks, so one node's
// callbacks never run concurrently.
//
// When a callback publishes to an idle node, that node goes into the publishing worker's
// "next" slot and runs on the same thread right after the current node yields (cache-hot,
// no wake-up: the in-process hop). Other ready nodes go to a shared queue served by the other
// workers. A timer thread turns timer deadlines, one-shot calls and delayed edges into work.
// Queue policies on a full edge: drop_oldest drops the oldest message (counted), fail stops the
// run with an error naming the edge, block makes the publisher wait — and, if the consumer is
// waiting in a ready queue, run it on the publisher's thread so that blocking cannot deadlock.
#include <fmt/format.h>

#include <chrono>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif
#include <queue>
#include <thread>

#include "runtime_internal.h"

namespace {
// One pause of a spin-wait loop: tells the core that this thread waits (x86 PAUSE, ARM YIELD), so a
// robot PC of either architecture builds and the sibling hyper-thread is not starved.
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#elif defined(__aarch64__) || defined(__arm__)
  asm volatile("yield" ::: "memory");
#else
  std::this_thread::yield();
#endif
}
}  // namespace

namespace topspin::detail {
namespace {

enum NodeState : int { kIdle = 0, kScheduled = 1, kRunning = 2, kDirty = 3 };

class RealtimeExecutor;
struct WorkerLocal {
  RealtimeExecutor* executor = nullptr;
  NodeRuntime* next = nullptr;
  int next_streak = 0;
};
thread_local WorkerLocal t_worker;

class RealtimeExecutor final : public Executor {
 public:
  RealtimeExecutor(RunShared& shared, int workers) : shared_(shared) {
    const int hw = static_cast<int>(std::thread::hardware_concurrency());
    workers_wanted_ = workers > 0 ? workers : std::max(2, hw);
  }

  Time now() const override {
    return Time{std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0_).count()};
  }
  bool realtime() const override { return true; }

  void publish(NodeRuntime& from, OutputRuntime& out, Packet&& packet) override {
    const std::size_t n = out.edges.size();
    for (std::size_t i = 0; i < n; ++i) {
      EdgeRuntime& edge = *out.edges[i];
      Packet p = (i + 1 == n) ? std::move(packet) : packet;
      if (edge.def->delay.ns > 0) {
        add_timer_entry(Entry{now() + edge.def->delay, 0, EntryKind::kDelayed, nullptr, nullptr, &edge, std::move(p)});
      } else {
        push_edge(edge, std::move(p), &from);
      }
    }
  }

  void timer_added(NodeRuntime& node, std::size_t index) override {
    auto state = std::make_shared<TimerState>();
    state->node = &node;
    state->period = node.timers[index].period;
    state->callback = node.timers[index].callback;
    const Time first = (started_ ? now() : Time{}) + node.timers[index].phase;
    add_timer_entry(Entry{first, 0, EntryKind::kTick, &node, state, nullptr, {}});
  }

  void call_at(NodeRuntime& node, Time t, std::function<void()> fn) override {
    auto state = std::make_shared<TimerState>();
    state->node = &node;
    state->callback = std::move(fn);
    add_timer_entry(Entry{t, 0, EntryKind::kCall, &node, state, nullptr, {}});
  }

  void node_finished(NodeRuntime&) override {}  // entries of finished nodes are dropped when due

  void stop_requested() override { wake_all(); }

  void run(std::vector<std::unique_ptr<NodeRuntime>>& nodes, std::optional<Duration> duration) override {
    t0_ = std::chrono::steady_clock::now();
    end_ = duration ? Time{} + *duration : Time::max();
    // start() goes through each node's own work list, ahead of any data, so it is serialised
    // with the node's handlers like every other callback.
    for (auto& n : nodes) {
      NodeRuntime* node = n.get();
      node->started = true;
      push_work(*node, [node] { node->node->start(*node); });
    }
    started_ = true;
    std::vector<std::thread> threads;
    for (int i = 0; i < workers_wanted_; ++i) threads.emplace_back([this] { worker_loop(); });
    std::thread timer([this] { timer_loop(); });
    {
      std::unique_lock lock(done_mutex_);
      const std::atomic<bool>* cancel = shared_.options->cancel;
      while (!done_cv_.wait_for(lock, std::chrono::milliseconds(50),
                                [this] { return shared_.stop.load() || outstanding_.load() == 0; })) {
        if (cancel && cancel->load()) {
          lock.unlock();
          shared_.stop_with("interrupted", RunStatus::kInterrupted);
          lock.lock();
        }
      }
    }
    if (!shared_.stop.load()) shared_.stop_with("no work left");
    done_.store(true);
    wake_all();
    for (auto& t : threads) t.join();
    timer.join();
    stop_nodes(nodes);
  }

 private:
  struct TimerState {
    NodeRuntime* node = nullptr;
    Duration period{};
    std::function<void()> callback;
    std::atomic<bool> tick_pending{false};
  };
  enum class EntryKind { kTick, kCall, kDelayed };
  struct Entry {
    Time due;
    std::uint64_t seq;
    EntryKind kind;
    NodeRuntime* node;
    std::shared_ptr<TimerState> state;
    EdgeRuntime* edge;
    Packet packet;
  };
  struct Later {
    bool operator()(const Entry& a, const Entry& b) const { return a.due != b.due ? a.due > b.due : a.seq > b.seq; }
  };

  // ---- work accounting: the run ends when nothing is outstanding ----
  void add_outstanding() { outstanding_.fetch_add(1, std::memory_order_relaxed); }
  void done_outstanding() {
    if (outstanding_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard lock(done_mutex_);
      done_cv_.notify_all();
    }
  }

  void wake_all() {
    { std::lock_guard lock(ready_mutex_); }
    ready_cv_.notify_all();
    { std::lock_guard lock(timer_mutex_); }
    timer_cv_.notify_all();
    { std::lock_guard lock(done_mutex_); }
    done_cv_.notify_all();
  }

  // ---- timers, calls, delayed edges ----
  void add_timer_entry(Entry e) {
    add_outstanding();
    {
      std::lock_guard lock(timer_mutex_);
      e.seq = timer_seq_++;
      const bool earliest = timers_.empty() || e.due < timers_.top().due;
      timers_.push(std::move(e));
      if (!earliest) return;
    }
    timer_cv_.notify_one();
  }

  void timer_loop() {
    std::unique_lock lock(timer_mutex_);
    while (!done_.load()) {
      const Time t = now();
      if (t >= end_) {
        lock.unlock();
        shared_.stop_with("duration reached");
        wake_all();
        return;
      }
      if (timers_.empty() || timers_.top().due > t) {
        const Time wake = timers_.empty() ? end_ : std::min(timers_.top().due, end_);
        const auto deadline = t0_ + std::chrono::nanoseconds(std::min<std::int64_t>(wake.ns, t.ns + 100'000'000));
        timer_cv_.wait_until(lock, deadline);
        continue;
      }
      Entry e = std::move(const_cast<Entry&>(timers_.top()));
      timers_.pop();
      lock.unlock();
      fire(std::move(e), t);
      lock.lock();
    }
  }

  void fire(Entry&& e, Time t) {
    switch (e.kind) {
      case EntryKind::kTick: {
        NodeRuntime& node = *e.node;
        if (node.finished_shared.load() || shared_.stop.load()) break;
        auto state = e.state;
        if (!state->tick_pending.exchange(true)) {
          push_work(node, [state, &node] {
            state->tick_pending.store(false);
            if (!node.finished_shared.load()) state->callback();
          });
        }
        // Next deadline on the period grid; ticks missed while the node was busy are skipped.
        Time next = e.due + state->period;
        if (next <= t) next = e.due + state->period * ((t - e.due).ns / state->period.ns + 1);
        add_timer_entry(Entry{next, 0, EntryKind::kTick, &node, state, nullptr, {}});
        break;
      }
      case EntryKind::kCall: {
        auto state = e.state;
        NodeRuntime& node = *e.node;
        if (!node.finished_shared.load() && !shared_.stop.load())
          push_work(node, [state, &node] {
            if (!node.finished_shared.load()) state->callback();
          });
        break;
      }
      case EntryKind::kDelayed:
        if (!shared_.stop.load()) {
          if (!try_push_edge(*e.edge, e.packet)) {  // a blocking edge is full: retry shortly
            e.due = t + Duration::microseconds(100);
            add_timer_entry(std::move(e));
          }
        }
        break;
    }
    done_outstanding();
  }

  // ---- edges ----
  // Non-blocking push (timer thread). Returns false only for a full blocking edge.
  bool try_push_edge(EdgeRuntime& edge, Packet& p) {
    {
      std::lock_guard lock(edge.mutex);
      if (edge.queue.size() >= edge.def->queue_size) {
        switch (edge.def->policy) {
          case QueuePolicy::kDropOldest:
            edge.queue.pop_front();
            edge.dropped.fetch_add(1, std::memory_order_relaxed);
            done_outstanding();
            break;
          case QueuePolicy::kFail:
            shared_.fail(edge.source->def->name,
                         fmt::format("queue of edge {} is full ({} messages, policy fail)", edge.label,
                                     edge.def->queue_size));
            wake_all();
            return true;
          case QueuePolicy::kBlock:
            return false;
        }
      }
      add_outstanding();
      edge.queue.push_back(std::move(p));
    }
    notify(*edge.target);
    return true;
  }

  void push_edge(EdgeRuntime& edge, Packet&& p, NodeRuntime* publisher) {
    while (!try_push_edge(edge, p)) {
      if (shared_.stop.load()) return;  // the run is ending: the message is not delivered
      // Blocked. If the consumer waits in a ready queue, run it here; otherwise wait for space.
      NodeRuntime& target = *edge.target;
      int expected = kScheduled;
      if (&target != publisher && target.state.compare_exchange_strong(expected, kRunning)) {
        drain(target, /*inline_run=*/true);
        continue;
      }
      std::unique_lock lock(edge.mutex);
      edge.space.wait_for(lock, std::chrono::milliseconds(1),
                          [&] { return edge.queue.size() < edge.def->queue_size || shared_.stop.load(); });
    }
  }

  // ---- node scheduling ----
  void push_work(NodeRuntime& node, std::function<void()> fn) {
    add_outstanding();
    {
      std::lock_guard lock(node.work_mutex);
      node.work.push_back(std::move(fn));
    }
    notify(node);
  }

  void notify(NodeRuntime& node) {
    int s = node.state.load(std::memory_order_acquire);
    while (true) {
      if (s == kIdle) {
        if (node.state.compare_exchange_weak(s, kScheduled, std::memory_order_acq_rel)) {
          make_ready(node);
          return;
        }
      } else if (s == kRunning) {
        if (node.state.compare_exchange_weak(s, kDirty, std::memory_order_acq_rel)) return;
      } else {
        return;  // already scheduled, or running and marked dirty
      }
    }
  }

  void make_ready(NodeRuntime& node) {
    if (t_worker.executor == this && t_worker.next == nullptr && t_worker.next_streak < 32) {
      t_worker.next = &node;
      return;
    }
    {
      std::lock_guard lock(ready_mutex_);
      ready_.push_back(&node);
      ready_count_.store(ready_.size(), std::memory_order_release);
    }
    ready_cv_.notify_one();
  }

  // One item of the node's pending work: due timer ticks and calls first, then the input edge
  // whose oldest message has the smallest stamp (so a node sees its inputs in stamp order).
  bool run_one(NodeRuntime& node) {
    std::function<void()> fn;
    {
      std::lock_guard lock(node.work_mutex);
      if (!node.work.empty()) {
        fn = std::move(node.work.front());
        node.work.pop_front();
      }
    }
    if (fn) {
      node.invoke(fn);
      done_outstanding();
      return true;
    }
    EdgeRuntime* best = nullptr;
    Time best_stamp = Time::max();
    for (EdgeRuntime* edge : node.in_edges) {
      std::lock_guard lock(edge->mutex);
      if (!edge->queue.empty() && edge->queue.front().stamp < best_stamp) {
        best = edge;
        best_stamp = edge->queue.front().stamp;
      }
    }
    if (!best) return false;
    Packet p;
    {
      std::lock_guard lock(best->mutex);
      p = std::move(best->queue.front());
      best->queue.pop_front();
    }
    best->space.notify_one();
    if (!shared_.stop.load()) node.deliver(*best, p, now());
    done_outstanding();
    return true;
  }

  void drain(NodeRuntime& node, bool inline_run) {
    int budget = 64;
    while (true) {
      if (shared_.stop.load()) {
        discard(node);
      } else if (run_one(node)) {
        if (--budget > 0 || inline_run) continue;
        node.state.store(kScheduled, std::memory_order_release);  // yield to other nodes
        make_ready(node);
        return;
      }
      int expected = kRunning;
      if (node.state.compare_exchange_strong(expected, kIdle, std::memory_order_acq_rel)) return;
      node.state.store(kRunning, std::memory_order_release);  // new work arrived meanwhile
    }
  }

  // The run is stopping: drop the node's pending work so the accounting reaches zero.
  void discard(NodeRuntime& node) {
    std::deque<std::function<void()>> work;
    {
      std::lock_guard lock(node.work_mutex);
      work.swap(node.work);
    }
    for (std::size_t i = 0; i < work.size(); ++i) done_outstanding();
    for (EdgeRuntime* edge : node.in_edges) {
      std::size_t n;
      {
        std::lock_guard lock(edge->mutex);
        n = edge->queue.size();
        edge->queue.clear();
      }
      edge->space.notify_all();
      for (std::size_t i = 0; i < n; ++i) done_outstanding();
    }
  }

  NodeRuntime* pop_ready() {
    // Spin briefly before sleeping: a hop to another worker then costs no futex wake-up.
    for (int i = 0; i < 2000 && ready_count_.load(std::memory_order_acquire) == 0 && !done_.load(); ++i) cpu_relax();
    std::unique_lock lock(ready_mutex_);
    ready_cv_.wait_for(lock, std::chrono::milliseconds(20), [this] { return !ready_.empty() || done_.load(); });
    if (ready_.empty()) return nullptr;
    NodeRuntime* n = ready_.front();
    ready_.pop_front();
    ready_count_.store(ready_.size(), std::memory_order_release);
    return n;
  }

  void worker_loop() {
    t_worker.executor = this;
    while (!done_.load()) {
      NodeRuntime* node = nullptr;
      if (t_worker.next) {
        node = t_worker.next;
        t_worker.next = nullptr;
        ++t_worker.next_streak;
      } else {
        t_worker.next_streak = 0;
        node = pop_ready();
      }
      if (!node) continue;
      int expected = kScheduled;
      if (node->state.compare_exchange_strong(expected, kRunning, std::memory_order_acq_rel)) drain(*node, false);
    }
    // Hand back a node left in the slot so stop-time accounting can reach it.
    if (t_worker.next) {
      NodeRuntime* node = t_worker.next;
      t_worker.next = nullptr;
      int expected = kScheduled;
      if (node->state.compare_exchange_strong(expected, kRunning)) {
        discard(*node);
        node->state.store(kIdle);
      }
    }
    t_worker.executor = nullptr;
  }

  RunShared& shared_;
  int workers_wanted_ = 2;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  Time end_ = Time::max();
  std::atomic<bool> started_{false};
  std::atomic<bool> done_{false};
  std::atomic<std::int64_t> outstanding_{0};
  std::mutex done_mutex_;
  std::condition_variable done_cv_;
  std::mutex ready_mutex_;
  std::condition_variable ready_cv_;
  std::deque<NodeRuntime*> ready_;
  std::atomic<std::size_t> ready_count_{0};
  std::mutex timer_mutex_;
  std::condition_variable timer_cv_;
  std::priority_queue<Entry, std::vector<Entry>, Later> timers_;
  std::uint64_t timer_seq_ = 0;
};

}  // namespace

std::unique_ptr<Executor> make_realtime_executor(RunShared& shared, int workers) {
  return std::make_unique<RealtimeExecutor>(shared, workers);
}

}  // namespace topspin::detail
