// SIGKILL safety of McapWriter: a child process records with a short flush interval and is
// killed with SIGKILL mid-run; the reader recovers every message up to the last chunk that had
// reached the kernel, and none after it. The child reports through a pipe, before and after each
// chunk's write(2), how many messages that chunk makes durable, so the test knows the two
// possible answers exactly.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <thread>

#include "recording_test_util.h"

using namespace topspin;
using namespace topspin::test;
namespace fs = std::filesystem;

namespace {

[[noreturn]] void child_records(const std::string& path, int report_fd) {
  auto report = [report_fd](char kind, std::uint64_t n) {
    char buf[48];
    const int len = std::snprintf(buf, sizeof buf, "%c %llu\n", kind, static_cast<unsigned long long>(n));
    if (::write(report_fd, buf, static_cast<std::size_t>(len)) != len) ::_exit(4);
  };
  try {
    McapWriterOptions o;
    o.flush_interval_s = 0.02;  // time-based chunks ...
    o.chunk_size = 1 << 14;     // ... and size-based ones
    o.on_chunk_closing = [&](std::uint64_t n) { report('P', n); };
    o.on_chunk_written = [&](std::uint64_t n, std::uint64_t) { report('W', n); };
    McapWriter w(path, o);
    w.write_metadata("topspin.manifest", {{"manifest_json", "{}"}});
    const auto ch = w.add_packet_channel("src.out", message_type<Scalar>());
    for (std::int64_t i = 0; i < 5'000'000; ++i) {
      const Time t{i * 1000};
      w.write_packet(ch, make_packet(t, Scalar{static_cast<double>(i), "m" + std::to_string(i)}),
                     static_cast<std::uint64_t>(t.ns), static_cast<std::uint64_t>(t.ns));
      if (i % 10 == 9) std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  } catch (...) {
    ::_exit(5);
  }
  ::_exit(3);  // not killed in time
}

struct Reports {
  std::uint64_t last_closing = 0, last_written = 0;
  int written = 0;
};
void parse(const std::string& text, Reports& r) {
  std::istringstream in(text);
  char kind;
  unsigned long long n;
  while (in >> kind >> n) {
    if (kind == 'P') r.last_closing = n;
    if (kind == 'W') {
      r.last_written = n;
      ++r.written;
    }
  }
}

TEST(McapSigkill, RecoversExactlyTheChunksThatReachedTheKernel) {
  const fs::path dir = scratch_dir("kill");
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const fs::path file = dir / ("r" + std::to_string(round) + ".mcap");
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::close(fds[0]);
      child_records(file.string(), fds[1]);
    }
    ::close(fds[1]);
    // Wait for a few chunks (4, 9, 14 in the three rounds), then kill without warning.
    const int wanted = 4 + 5 * round;
    std::string text;
    Reports seen;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (seen.written < wanted && std::chrono::steady_clock::now() < deadline) {
      pollfd p{fds[0], POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(fds[0], buf, sizeof buf);
      if (n <= 0) break;
      text.append(buf, static_cast<std::size_t>(n));
      seen = Reports{};
      parse(text, seen);
    }
    // Land the kill at different points of the flush cycle.
    std::this_thread::sleep_for(std::chrono::microseconds(1500 * round));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child exited by itself: " << status;
    char buf[4096];
    for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
    ::close(fds[0]);
    Reports final;
    parse(text, final);
    ASSERT_GE(final.written, wanted);

    McapReader r = McapReader::open(file.string());
    EXPECT_EQ(r.status(), McapReadStatus::kTruncated) << r.status_text();
    ASSERT_NE(r.find_metadata("topspin.manifest"), nullptr);
    const std::uint64_t k = r.message_count();
    // Killed after the last reported write: exactly that many. Killed between the report before
    // a write and the one after it: that chunk may or may not have reached the kernel.
    EXPECT_TRUE(k == final.last_written || k == final.last_closing)
        << "recovered " << k << ", last written " << final.last_written << ", last closing " << final.last_closing;
    ASSERT_GT(k, 0u);
    const auto ms = r.read_messages();
    ASSERT_EQ(ms.size(), k);
    for (std::uint64_t i = 0; i < k; ++i) {
      ASSERT_EQ(ms[i].sequence, i);
      ASSERT_EQ(ms[i].log_time, i * 1000);
      const Packet p = r.decode(ms[i]);
      ASSERT_EQ(p.get<Scalar>().value, static_cast<double>(i));
      ASSERT_EQ(p.get<Scalar>().label, "m" + std::to_string(i));
    }
    // Every recovered chunk is whole; nothing of a later chunk was returned.
    std::uint64_t in_chunks = 0;
    for (const auto& c : r.chunks()) in_chunks += c.message_count;
    EXPECT_EQ(in_chunks, k);
    EXPECT_LE(r.stop_offset(), r.file_size());
  }
}

}  // namespace
