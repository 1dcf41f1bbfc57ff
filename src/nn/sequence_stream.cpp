#include "nn/sequence_stream.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "core/error.h"

namespace psp::nn {

bool StreamParams::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(memory_mb > 0)) return fail("memory_mb must be > 0");
  if (read_ahead < 1) return fail("read_ahead must be >= 1");
  if (threads < 1) return fail("threads must be >= 1");
  if (admit_per_step < 1) return fail("admit_per_step must be >= 1");
  if (world < 1 || rank < 0 || rank >= world) return fail("rank must be in 0 .. world - 1");
  return true;
}

double sequence_mb(const Sequence& s) {
  return double(s.x.size() + s.y.size()) * sizeof(float) / 1e6;
}

namespace {

// Reader threads over a file order (cyclic or once): item k is claimed by any thread, handed out
// strictly in order k = 0, 1, 2, ... and at most `ahead` items are decoded or waiting.
class Reader {
 public:
  Reader(std::vector<std::string> order, bool cyclic, const SequenceStream::Loader& load, int ahead,
         int threads)
      : order_(std::move(order)), cyclic_(cyclic), load_(load), ahead_(ahead) {
    for (int t = 0; t < threads; ++t) pool_.emplace_back([this] { work(); });
  }
  ~Reader() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    for (auto& t : pool_) t.join();
  }
  /// The next sequence in order (waits for it); the loader's exception if it failed.
  Sequence take(double* wait_s) {
    std::unique_lock<std::mutex> lock(mu_);
    const auto t0 = std::chrono::steady_clock::now();
    cv_.wait(lock, [&] { return done_.count(next_take_) || error_; });
    *wait_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!done_.count(next_take_)) std::rethrow_exception(error_);
    Sequence s = std::move(done_[next_take_]);
    done_.erase(next_take_++);
    cv_.notify_all();
    return s;
  }

 private:
  void work() {
    for (;;) {
      long k;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [&] { return stop_ || error_ || next_claim_ < next_take_ + ahead_; });
        if (stop_ || error_ || (!cyclic_ && next_claim_ >= long(order_.size()))) return;
        k = next_claim_++;
      }
      try {
        Sequence s = load_(order_[size_t(k % long(order_.size()))]);
        std::lock_guard<std::mutex> lock(mu_);
        done_[k] = std::move(s);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu_);
        if (!error_) error_ = std::current_exception();
      }
      cv_.notify_all();
    }
  }

  const std::vector<std::string> order_;
  const bool cyclic_;
  const SequenceStream::Loader& load_;
  const long ahead_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<long, Sequence> done_;
  long next_claim_ = 0, next_take_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> pool_;  // last: started after everything above exists
};

}  // namespace

constexpr const char* kNoUsable =
    "training data: no sequence of this rank's shard has 2 frames or more";

struct SequenceStream::Impl {
  long all_files = 0;              // over every rank
  std::vector<std::string> shard;  // this rank's files, in the given order
  Loader load;
  StreamParams p;
  StreamStats stats;
  std::unique_ptr<Reader> reader;
  std::deque<Sequence> pool;  // oldest first (resident: every sequence, once read)
  std::optional<Sequence> pending;

  // reads the reader's next sequence into s; false (counted as skipped) if it has < 2 frames
  bool take(Sequence& s) {
    s = reader->take(&stats.wait_s);
    ++stats.reads;
    if (s.frames >= 2) return true;
    ++stats.skipped;
    return false;
  }
  // the next sequence with 2 frames or more (the reader cycles: a shard of none would not end)
  Sequence next() {
    Sequence s;
    for (long k = 0; !take(s); ++k)
      if (k >= long(shard.size())) throw Error(kNoUsable);
    return s;
  }
  // enters the pool, the oldest leaving first while it would exceed the budget
  void admit(Sequence s) {
    const double mb = sequence_mb(s);
    while (!pool.empty() && stats.resident_mb + mb > p.memory_mb) {
      stats.resident_mb -= sequence_mb(pool.front());
      pool.pop_front();
    }
    stats.resident_mb += mb;
    stats.peak_mb = std::max(stats.peak_mb, stats.resident_mb);
    pool.push_back(std::move(s));
  }
  void load_resident() {
    reader = std::make_unique<Reader>(shard, false, load, p.read_ahead, p.threads);
    for (size_t k = 0; k < shard.size(); ++k) {
      Sequence s;
      if (!take(s)) continue;
      stats.resident_mb += sequence_mb(s);
      pool.push_back(std::move(s));
    }
    reader.reset();
    stats.peak_mb = stats.resident_mb;
    if (pool.empty()) throw Error(kNoUsable);
  }
  void start_streamed_epoch(int epoch) {
    reader.reset();
    pool.clear();
    pending.reset();
    stats.resident_mb = 0;
    std::vector<std::string> order = shard;
    std::mt19937_64 rng(p.seed * 0x9E3779B97F4A7C15ULL + std::uint64_t(epoch) * 7919 + 1);
    std::shuffle(order.begin(), order.end(), rng);
    reader = std::make_unique<Reader>(std::move(order), true, load, p.read_ahead, p.threads);
    // fill the pool up to the budget (never the same sequence twice)
    for (const long start = stats.reads; stats.reads - start < long(shard.size());) {
      Sequence s;
      if (!take(s)) continue;
      if (!pool.empty() && stats.resident_mb + sequence_mb(s) > p.memory_mb) {
        pending = std::move(s);
        return;
      }
      admit(std::move(s));
    }
    // the whole shard fitted (its size was not known): resident from now on
    reader.reset();
    if (pool.empty()) throw Error(kNoUsable);
    stats.resident = true;
  }
};

SequenceStream::SequenceStream(const std::vector<StreamFile>& files, Loader load,
                               const StreamParams& params)
    : impl_(std::make_unique<Impl>()) {
  std::string err;
  if (!params.validate(&err)) throw Error("sequence stream: " + err);
  Impl& m = *impl_;
  m.all_files = long(files.size());
  m.load = std::move(load);
  m.p = params;
  double known_mb = 0;
  bool all_known = true;
  for (size_t i = 0; i < files.size(); ++i)
    if (int(i % size_t(params.world)) == params.rank) {
      m.shard.push_back(files[i].path);
      all_known = all_known && files[i].mb >= 0;
      known_mb += std::max(0.0, files[i].mb);
    }
  if (m.shard.empty())
    throw Error("training data: rank " + std::to_string(params.rank) + " of " +
                std::to_string(params.world) + " has no file (" + std::to_string(files.size()) +
                " files for " + std::to_string(params.world) + " ranks)");
  m.stats.shard_files = long(m.shard.size());
  m.stats.resident = all_known && known_mb <= params.memory_mb;
}

SequenceStream::~SequenceStream() = default;

long SequenceStream::epoch_sequences() const { return impl_->all_files; }

void SequenceStream::begin_epoch(int epoch) {
  Impl& m = *impl_;
  if (!m.stats.resident)
    m.start_streamed_epoch(epoch);
  else if (m.pool.empty())  // resident: read once
    m.load_resident();
}

void SequenceStream::begin_step() {
  Impl& m = *impl_;
  if (m.stats.resident) return;
  for (int k = 0; k < m.p.admit_per_step; ++k) {
    if (m.pending) {
      m.admit(std::move(*m.pending));
      m.pending.reset();
    } else {
      m.admit(m.next());
    }
  }
}

const Sequence& SequenceStream::pick(std::mt19937_64& rng) {
  const std::deque<Sequence>& pool = impl_->pool;
  if (pool.empty()) throw Error("sequence stream: pick before begin_epoch");
  return pool[std::uniform_int_distribution<size_t>(0, pool.size() - 1)(rng)];
}

StreamStats SequenceStream::stats() const { return impl_->stats; }

}  // namespace psp::nn
