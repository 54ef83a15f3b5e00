// The learner: configuration and presets, update() input checks, bit-exact
// determinism per seed, state (de)serialisation, no allocation in a steady
// update step, and act().
#include <gtest/gtest.h>

#include <execinfo.h>
#include <link.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <functional>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/io/byte_stream.hpp"
#include "opac/nn/gemm_bf16.hpp"
#include "opac/learner/learner.hpp"
#include "opac/util/blas_threads.hpp"
#include "learner_probe.hpp"

// ---------------------------------------------------------------------------
// Allocation counting.
//
// Every global operator new/delete is replaced. Eigen, however, allocates its
// matrices with std::malloc, not operator new, so counting operator new alone
// would never see a matrix being resized inside update(). The C allocation
// entry points (malloc, calloc, realloc, memalign, aligned_alloc,
// posix_memalign) are therefore interposed too and forwarded to glibc's
// __libc_* implementations. While counting is on, the first few allocations
// print a backtrace to stderr so that a failure says where it allocated.
//
// An allocation made by OpenBLAS itself is counted apart, by the address it
// was called from: on AVX-512 cores OpenBLAS's small-matrix sgemm kernels
// (SKYLAKEX) take a scratch buffer with malloc on every call, whoever calls
// them. That is the BLAS library's own behaviour, chosen by the core it runs
// on; the tests hold our code, Eigen included, to no allocation at all.
// ---------------------------------------------------------------------------
extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t n, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void __libc_free(void* p);
}

namespace alloc_count {

std::atomic<bool> enabled{false};
std::atomic<long> new_calls{0};     // operator new (any overload)
std::atomic<long> malloc_calls{0};  // C allocation functions, including those behind operator new
std::atomic<long> blas_calls{0};    // C allocation functions called from inside libopenblas
std::atomic<int> traces_left{0};
thread_local bool in_hook = false;

// The address range of libopenblas's loaded segments (empty if not loaded).
struct Range {
  uintptr_t begin = 0, end = 0;
  bool contains(const void* p) const {
    const auto a = reinterpret_cast<uintptr_t>(p);
    return a >= begin && a < end;
  }
};
Range blas_range;

int find_blas(struct dl_phdr_info* info, size_t, void*) {
  if (info->dlpi_name == nullptr || std::strstr(info->dlpi_name, "libopenblas") == nullptr) return 0;
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const auto& ph = info->dlpi_phdr[i];
    if (ph.p_type != PT_LOAD) continue;
    const uintptr_t b = info->dlpi_addr + ph.p_vaddr, e = b + ph.p_memsz;
    if (blas_range.begin == 0 || b < blas_range.begin) blas_range.begin = b;
    if (e > blas_range.end) blas_range.end = e;
  }
  return 1;
}
// Called once in main, before anything is counted.
void locate_blas() { dl_iterate_phdr(find_blas, nullptr); }

void trace(const char* what, size_t size) {
  if (in_hook) return;
  in_hook = true;
  if (traces_left.fetch_sub(1) > 0) {
    char line[128];
    const int n = std::snprintf(line, sizeof(line), "\n=== counted allocation: %s(%zu) ===\n", what, size);
    if (n > 0) {
      const ssize_t ignored = write(2, line, static_cast<size_t>(n));
      (void)ignored;
    }
    void* frames[48];
    const int depth = backtrace(frames, 48);
    backtrace_symbols_fd(frames, depth, 2);
  }
  in_hook = false;
}

// caller: the address the allocation function was called from.
inline void on_malloc(const char* what, size_t size, const void* caller) {
  if (enabled.load(std::memory_order_relaxed)) {
    if (blas_range.contains(caller)) {
      blas_calls.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    malloc_calls.fetch_add(1, std::memory_order_relaxed);
    trace(what, size);
  }
}
inline void on_new(size_t size) {
  if (enabled.load(std::memory_order_relaxed)) {
    new_calls.fetch_add(1, std::memory_order_relaxed);
    trace("operator new", size);
  }
}

void* allocate(size_t size) {
  on_new(size);
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* allocate_nothrow(size_t size) noexcept {
  on_new(size);
  return std::malloc(size == 0 ? 1 : size);
}
void* allocate_aligned(size_t size, std::align_val_t al) {
  on_new(size);
  void* p = nullptr;
  const size_t a = std::max(static_cast<size_t>(al), sizeof(void*));
  if (posix_memalign(&p, a, size == 0 ? 1 : size) != 0) throw std::bad_alloc();
  return p;
}
void* allocate_aligned_nothrow(size_t size, std::align_val_t al) noexcept {
  on_new(size);
  void* p = nullptr;
  const size_t a = std::max(static_cast<size_t>(al), sizeof(void*));
  if (posix_memalign(&p, a, size == 0 ? 1 : size) != 0) return nullptr;
  return p;
}

// Counts allocations in a scope.
struct Scope {
  long new0, malloc0, blas0;
  // traces >= 0 resets the number of backtraces still to print.
  explicit Scope(int traces = -1) {
    if (traces >= 0) traces_left.store(traces);
    new0 = new_calls.load();
    malloc0 = malloc_calls.load();
    blas0 = blas_calls.load();
    enabled.store(true);
  }
  void stop() { enabled.store(false); }
  ~Scope() { enabled.store(false); }
  long news() const { return new_calls.load() - new0; }
  long mallocs() const { return malloc_calls.load() - malloc0; }
  long blas_mallocs() const { return blas_calls.load() - blas0; }
};

}  // namespace alloc_count

// AddressSanitizer owns malloc and operator new: under ./opac test --sanitize
// nothing is interposed and the allocation tests are skipped.
#ifdef OPAC_SANITIZE
#define SKIP_IF_ALLOCATIONS_UNCOUNTED() GTEST_SKIP() << "allocation counting replaces malloc, which AddressSanitizer owns"
#else
#define SKIP_IF_ALLOCATIONS_UNCOUNTED() (void)0

extern "C" {
void* malloc(size_t size) noexcept {
  alloc_count::on_malloc("malloc", size, __builtin_return_address(0));
  return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) noexcept {
  alloc_count::on_malloc("calloc", n * size, __builtin_return_address(0));
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) noexcept {
  alloc_count::on_malloc("realloc", size, __builtin_return_address(0));
  return __libc_realloc(p, size);
}
void* memalign(size_t alignment, size_t size) noexcept {
  alloc_count::on_malloc("memalign", size, __builtin_return_address(0));
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) noexcept {
  alloc_count::on_malloc("aligned_alloc", size, __builtin_return_address(0));
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) noexcept {
  alloc_count::on_malloc("posix_memalign", size, __builtin_return_address(0));
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}

void* operator new(size_t size) { return alloc_count::allocate(size); }
void* operator new[](size_t size) { return alloc_count::allocate(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { return alloc_count::allocate_nothrow(size); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { return alloc_count::allocate_nothrow(size); }
void* operator new(size_t size, std::align_val_t al) { return alloc_count::allocate_aligned(size, al); }
void* operator new[](size_t size, std::align_val_t al) { return alloc_count::allocate_aligned(size, al); }
void* operator new(size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return alloc_count::allocate_aligned_nothrow(size, al);
}
void* operator new[](size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return alloc_count::allocate_aligned_nothrow(size, al);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#endif  // OPAC_SANITIZE

namespace opac {

// OpenBLAS's thread count before any learner changed it (set in main()).
int initial_blas_threads = 1;

namespace {

constexpr int kObs = 5;
constexpr int kAct = 2;
constexpr int kBatch = 32;

LearnerConfig small_config(const std::string& preset, uint64_t seed = 1) {
  LearnerConfig c = LearnerConfig::preset_config(preset, kObs, kAct);
  c.hidden = {32, 32};
  c.batch_size = kBatch;
  c.seed = seed;
  // SALE's networks as small, and refreshes often enough that within the
  // tests' 50 updates every copy of its encoder moves.
  c.sale_zs_dim = 16;
  c.sale_hidden = 32;
  c.target_refresh_interval = 10;
  return c;
}

// A buffer of synthetic transitions, the same for the same arguments.
ReplayBuffer make_buffer(uint64_t sample_seed, int obs_dim = kObs, int act_dim = kAct, int count = 500,
                         uint64_t content_seed = 99) {
  ReplayBuffer buf(obs_dim, act_dim, static_cast<size_t>(count), sample_seed);
  Random r(content_seed);
  std::vector<float> s(obs_dim), a(act_dim), s2(obs_dim);
  for (int i = 0; i < count; ++i) {
    for (auto& x : s) x = static_cast<float>(r.uniform(-1, 1));
    for (auto& x : a) x = static_cast<float>(r.uniform(-1, 1));
    for (auto& x : s2) x = static_cast<float>(r.uniform(-1, 1));
    float reward = 0;
    for (int k = 0; k < act_dim; ++k) reward -= (a[k] - 0.3f * s[k % obs_dim]) * (a[k] - 0.3f * s[k % obs_dim]);
    const double u = r.uniform();
    buf.add(s.data(), a.data(), reward, s2.data(), u < 0.1, u > 0.95);
  }
  return buf;
}

bool same_parameters(const Mlp<float>& a, const Mlp<float>& b) {
  const VectorT<float>& pa = a.parameters();
  const VectorT<float>& pb = b.parameters();
  return pa.size() == pb.size() &&
         std::memcmp(pa.data(), pb.data(), sizeof(float) * static_cast<size_t>(pa.size())) == 0;
}

// Compares every network of two learners bit for bit; returns how many differ.
int differing_networks(const Learner& a, const Learner& b) {
  const auto na = a.networks();
  const auto nb = b.networks();
  EXPECT_EQ(na.size(), nb.size());
  int differ = 0;
  for (size_t k = 0; k < std::min(na.size(), nb.size()); ++k) differ += !same_parameters(*na[k], *nb[k]);
  return differ;
}

size_t expected_network_count(const LearnerConfig& c) {
  const size_t networks = 2 * static_cast<size_t>(c.num_critics) + 1 + (c.actor_target ? 1 : 0);
  // Under SALE two parts each (head, body), and the three encoders' f and g.
  return c.representation == Representation::kSale ? 2 * networks + 6 : networks;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "<no exception>";
}

class PerPreset : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Presets, PerPreset, ::testing::ValuesIn(LearnerConfig::preset_names()),
                         [](const ::testing::TestParamInfo<std::string>& info) { return info.param; });

// ---------------------------------------------------------------------------
// (a) Configuration.
// ---------------------------------------------------------------------------

TEST(LearnerConfig, PresetNames) {
  EXPECT_EQ(LearnerConfig::preset_names(), (std::vector<std::string>{"opac_mean", "opac_median", "sac", "td3", "td7", "opac_sale"}));
}

TEST(LearnerConfig, UnknownPresetThrowsNamingIt) {
  for (const std::string name : {"opac", "ddpg", "SAC", "", "td3 "}) {
    try {
      LearnerConfig::preset_config(name, 3, 2);
      ADD_FAILURE() << "preset '" << name << "' was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + name + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(LearnerConfig, OpacMeanPreset) {
  const LearnerConfig c = LearnerConfig::preset_config("opac_mean", 17, 6);
  EXPECT_EQ(c.preset, "opac_mean");
  EXPECT_EQ(c.obs_dim, 17);
  EXPECT_EQ(c.act_dim, 6);
  EXPECT_EQ(c.num_critics, 3);
  EXPECT_EQ(c.target_rule, TargetRule::kMeanOfSmallerTwo);
  EXPECT_EQ(c.actor_kind, ActorKind::kGaussian);
  EXPECT_TRUE(c.actor_target);
  EXPECT_DOUBLE_EQ(c.target_noise, 0.2);
  EXPECT_DOUBLE_EQ(c.target_noise_clip, 0.5);
  EXPECT_EQ(c.policy_delay, 2);
  EXPECT_TRUE(c.entropy);
  EXPECT_EQ(c.policy_critics, PolicyCritics::kFirst);
  EXPECT_NO_THROW(c.validate());
}

TEST(LearnerConfig, OpacMedianPreset) {
  const LearnerConfig c = LearnerConfig::preset_config("opac_median", 17, 6);
  EXPECT_EQ(c.preset, "opac_median");
  EXPECT_EQ(c.num_critics, 3);
  EXPECT_EQ(c.target_rule, TargetRule::kMedian);
  EXPECT_EQ(c.actor_kind, ActorKind::kGaussian);
  EXPECT_TRUE(c.actor_target);
  EXPECT_DOUBLE_EQ(c.target_noise, 0.2);
  EXPECT_DOUBLE_EQ(c.target_noise_clip, 0.5);
  EXPECT_EQ(c.policy_delay, 2);
  EXPECT_TRUE(c.entropy);
  EXPECT_EQ(c.policy_critics, PolicyCritics::kFirst);
  EXPECT_NO_THROW(c.validate());
}

TEST(LearnerConfig, SacPreset) {
  const LearnerConfig c = LearnerConfig::preset_config("sac", 17, 6);
  EXPECT_EQ(c.preset, "sac");
  EXPECT_EQ(c.num_critics, 2);
  EXPECT_EQ(c.target_rule, TargetRule::kMin);
  EXPECT_EQ(c.actor_kind, ActorKind::kGaussian);
  EXPECT_FALSE(c.actor_target);
  EXPECT_EQ(c.target_noise, 0.0);  // no target smoothing
  EXPECT_EQ(c.policy_delay, 1);
  EXPECT_TRUE(c.entropy);
  EXPECT_EQ(c.policy_critics, PolicyCritics::kMin);
  EXPECT_NO_THROW(c.validate());
}

// TD7's parts at the TD7 paper's settings: SALE, LAP, the clip, hard
// targets; td7 with TD3's target and its actor loss on the critics' mean,
// opac_sale with OPAC's target and the same parts. Neither turns TD7's
// policy checkpoints on: by the rule of
// docs/notes/2026-12-24-policy-checkpoints.md, Hopper's five seeds with them
// did not set td7 apart with intervals that do not overlap.
TEST(LearnerConfig, Td7AndOpacSalePresets) {
  for (const char* name : {"td7", "opac_sale"}) {
    SCOPED_TRACE(name);
    const LearnerConfig c = LearnerConfig::preset_config(name, 17, 6);
    EXPECT_EQ(c.preset, name);
    EXPECT_EQ(c.representation, Representation::kSale);
    EXPECT_EQ(c.sale_zs_dim, 256);
    EXPECT_EQ(c.sale_hidden, 256);
    EXPECT_EQ(c.replay, ReplayKind::kLap);
    EXPECT_TRUE(c.target_clip);
    EXPECT_EQ(c.target_update, TargetUpdate::kHard);
    EXPECT_EQ(c.target_refresh_interval, 250);
    EXPECT_TRUE(c.actor_target);
    EXPECT_EQ(c.policy_delay, 2);
    EXPECT_EQ(c.batch_size, 256);
    EXPECT_NO_THROW(c.validate());
  }
  const LearnerConfig td7 = LearnerConfig::preset_config("td7", 17, 6);
  EXPECT_EQ(td7.num_critics, 2);
  EXPECT_EQ(td7.target_rule, TargetRule::kMin);
  EXPECT_EQ(td7.actor_kind, ActorKind::kDeterministic);
  EXPECT_FALSE(td7.entropy);
  EXPECT_EQ(td7.policy_critics, PolicyCritics::kMean);
  const LearnerConfig sale = LearnerConfig::preset_config("opac_sale", 17, 6);
  EXPECT_EQ(sale.num_critics, 3);
  EXPECT_EQ(sale.target_rule, TargetRule::kMeanOfSmallerTwo);
  EXPECT_EQ(sale.actor_kind, ActorKind::kGaussian);
  EXPECT_TRUE(sale.entropy);
  EXPECT_EQ(sale.policy_critics, PolicyCritics::kFirst);
  // No preset turns policy checkpoints on.
  for (const std::string& name : LearnerConfig::preset_names()) {
    EXPECT_FALSE(LearnerConfig::preset_config(name, 17, 6).policy_checkpoints) << name;
  }
}

TEST(LearnerConfig, Td3Preset) {
  const LearnerConfig c = LearnerConfig::preset_config("td3", 17, 6);
  EXPECT_EQ(c.preset, "td3");
  EXPECT_EQ(c.num_critics, 2);
  EXPECT_EQ(c.target_rule, TargetRule::kMin);
  EXPECT_EQ(c.actor_kind, ActorKind::kDeterministic);
  EXPECT_TRUE(c.actor_target);
  EXPECT_DOUBLE_EQ(c.target_noise, 0.2);
  EXPECT_DOUBLE_EQ(c.target_noise_clip, 0.5);
  EXPECT_EQ(c.policy_delay, 2);
  EXPECT_FALSE(c.entropy);
  EXPECT_EQ(c.policy_critics, PolicyCritics::kFirst);
  EXPECT_DOUBLE_EQ(c.exploration_noise, 0.1);
  // The TD3 paper's network and optimizer.
  EXPECT_EQ(c.hidden, (std::vector<int>{400, 300}));
  EXPECT_DOUBLE_EQ(c.actor_lr, 1e-3);
  EXPECT_DOUBLE_EQ(c.critic_lr, 1e-3);
  EXPECT_EQ(c.batch_size, 100);
  EXPECT_NO_THROW(c.validate());
}

TEST_P(PerPreset, SharedDefaults) {
  // sac: the SAC paper's network and optimizer; td3 and both OPAC presets:
  // the TD3 paper's (OPAC's chosen by the settings study).
  // td7 and opac_sale: the TD7 paper's, which are the SAC paper's sizes.
  const bool sac = GetParam() == "sac" || GetParam() == "td7" || GetParam() == "opac_sale";
  for (int act_dim : {1, 6}) {
    const LearnerConfig c = LearnerConfig::preset_config(GetParam(), 17, act_dim);
    EXPECT_EQ(c.hidden, sac ? (std::vector<int>{256, 256}) : (std::vector<int>{400, 300}));
    EXPECT_DOUBLE_EQ(c.critic_lr, sac ? 3e-4 : 1e-3);
    EXPECT_DOUBLE_EQ(c.actor_lr, sac ? 3e-4 : 1e-3);
    EXPECT_EQ(c.batch_size, sac ? 256 : 100);
    EXPECT_DOUBLE_EQ(c.gamma, 0.99);
    EXPECT_DOUBLE_EQ(c.tau, 0.005);
    EXPECT_DOUBLE_EQ(c.alpha_lr, 3e-4);
    EXPECT_DOUBLE_EQ(c.adam_beta1, 0.9);
    EXPECT_DOUBLE_EQ(c.adam_beta2, 0.999);
    EXPECT_DOUBLE_EQ(c.adam_epsilon, 1e-8);
    EXPECT_DOUBLE_EQ(c.target_entropy, -static_cast<double>(act_dim));
    EXPECT_DOUBLE_EQ(c.initial_log_alpha, 0.0);
  }
  LearnerConfig small = small_config(GetParam());
  Learner learner(small);
  EXPECT_EQ(learner.log_alpha(), 0.0f);
  EXPECT_EQ(learner.num_updates(), 0);
  if (small.entropy) {
    EXPECT_EQ(learner.alpha(), 1.0f);
  } else {
    EXPECT_EQ(learner.alpha(), 0.0f);
  }
  EXPECT_EQ(learner.networks().size(), expected_network_count(small));
  if (learner.sale_model() != nullptr) return;  // SALE's networks: test_sale_learner
  EXPECT_EQ(learner.critics().size(), small.num_critics);
  EXPECT_EQ(learner.actor_target_network() != nullptr, small.actor_target);
  // Critic: concat(s, a) -> hidden -> 1; actor: s -> hidden -> 2 act (mean,
  // log-std) or act (deterministic).
  EXPECT_EQ(learner.critics().critic(0).sizes(), (std::vector<int>{kObs + kAct, 32, 32, 1}));
  EXPECT_EQ(learner.actor_network().sizes(),
            (std::vector<int>{kObs, 32, 32, small.actor_kind == ActorKind::kGaussian ? 2 * kAct : kAct}));
  // Targets start as copies of their networks.
  for (int i = 0; i < learner.critics().size(); ++i) {
    EXPECT_TRUE(same_parameters(learner.critics().critic(i), learner.critics().target(i))) << i;
  }
  if (Mlp<float>* t = learner.actor_target_network()) {
    EXPECT_TRUE(same_parameters(*t, learner.actor_network()));
  }
  // ... and the critics are initialised independently.
  EXPECT_FALSE(same_parameters(learner.critics().critic(0), learner.critics().critic(1)));
}

// One bad field: validate() and the learner's constructor both throw
// std::invalid_argument whose message names the field.
void expect_refused(const LearnerConfig& c, const std::string& field, const std::string& what_changed) {
  SCOPED_TRACE(c.preset + ": " + what_changed);
  try {
    c.validate();
    ADD_FAILURE() << "validate() accepted it";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not std::invalid_argument: " << e.what();
  }
  try {
    Learner learner(c);
    ADD_FAILURE() << "the learner accepted it";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not std::invalid_argument: " << e.what();
  }
}

TEST_P(PerPreset, ValidationNamesTheBadField) {
  const LearnerConfig good = small_config(GetParam());
  EXPECT_NO_THROW(good.validate());
  for (int v : {0, -1}) {
    LearnerConfig c = good;
    c.obs_dim = v;
    expect_refused(c, "obs_dim", "obs_dim " + std::to_string(v));
    c = good;
    c.act_dim = v;
    expect_refused(c, "act_dim", "act_dim " + std::to_string(v));
    c = good;
    c.batch_size = v;
    expect_refused(c, "batch_size", "batch_size " + std::to_string(v));
    c = good;
    c.policy_delay = v;
    expect_refused(c, "policy_delay", "policy_delay " + std::to_string(v));
    c = good;
    c.hidden = {v, 32};
    expect_refused(c, "hidden", "hidden[0] " + std::to_string(v));
    c = good;
    c.hidden = {32, v};
    expect_refused(c, "hidden", "hidden[1] " + std::to_string(v));
  }
  {
    LearnerConfig c = good;
    c.hidden.clear();
    expect_refused(c, "hidden", "no hidden layer");
  }
  for (double tau : {0.0, -0.1, 1.0000001, 2.0, std::nan("")}) {
    LearnerConfig c = good;
    c.tau = tau;
    expect_refused(c, "tau", "tau " + std::to_string(tau));
  }
  {
    LearnerConfig c = good;
    c.tau = 1.0;  // the upper end is allowed
    EXPECT_NO_THROW(c.validate());
  }
}

TEST(LearnerConfig, MedianAndMeanOfSmallerTwoNeedThreeCritics) {
  for (const std::string preset : {"opac_median", "opac_mean"}) {
    LearnerConfig c = small_config(preset);
    c.num_critics = 2;
    expect_refused(c, "num_critics", "2 critics");
    EXPECT_NE(message_of([&] { c.validate(); }).find(to_string(c.target_rule)), std::string::npos)
        << message_of([&] { c.validate(); });
  }
  LearnerConfig sac = small_config("sac");
  sac.target_rule = TargetRule::kMedian;
  expect_refused(sac, "num_critics", "sac with median");
}

TEST(LearnerConfig, EntropyNeedsTheGaussianActor) {
  LearnerConfig td3 = small_config("td3");
  td3.entropy = true;
  expect_refused(td3, "entropy", "td3 with entropy");
  LearnerConfig opac = small_config("opac_mean");
  opac.actor_kind = ActorKind::kDeterministic;
  expect_refused(opac, "entropy", "opac with a deterministic actor");
  opac.entropy = false;
  EXPECT_NO_THROW(opac.validate());
}

// ---------------------------------------------------------------------------
// (b) update() input checks.
// ---------------------------------------------------------------------------

TEST_P(PerPreset, UpdateRefusesABatchOfTheWrongSize) {
  Learner learner(small_config(GetParam()));
  ReplayBuffer buf = make_buffer(3);
  Batch<float> batch;
  const std::vector<uint8_t> before = learner.save_state();
  for (int n : {kBatch - 1, kBatch + 1, 1, 2 * kBatch}) {
    buf.sample(n, batch);
    EXPECT_THROW(learner.update(batch), std::invalid_argument) << "batch of " << n;
    EXPECT_EQ(learner.num_updates(), 0);
    EXPECT_EQ(learner.save_state(), before) << "a refused update changed the learner (batch of " << n << ")";
  }
  buf.sample(kBatch, batch);
  EXPECT_NO_THROW(learner.update(batch));
  EXPECT_EQ(learner.num_updates(), 1);
}

TEST_P(PerPreset, UpdateRefusesABatchOfTheWrongShape) {
  Learner learner(small_config(GetParam()));
  ReplayBuffer wide = make_buffer(3, kObs + 1, kAct);
  Batch<float> batch;
  wide.sample(kBatch, batch);
  EXPECT_ANY_THROW(learner.update(batch));
  ReplayBuffer other_act = make_buffer(3, kObs, kAct + 1);
  other_act.sample(kBatch, batch);
  EXPECT_ANY_THROW(learner.update(batch));
}

// ---------------------------------------------------------------------------
// (c) Determinism.
// ---------------------------------------------------------------------------

void train(Learner& learner, ReplayBuffer& buf, int updates) {
  Batch<float> batch;
  for (int k = 0; k < updates; ++k) {
    buf.sample(learner.config().batch_size, batch);
    learner.update(batch);
  }
}

TEST_P(PerPreset, SameSeedGivesBitIdenticalNetworks) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    LearnerConfig config = small_config(GetParam(), 17);
    config.threads = threads;
    Learner a(config), b(config);
    ReplayBuffer buf_a = make_buffer(5), buf_b = make_buffer(5);
    EXPECT_EQ(differing_networks(a, b), 0) << "initialisation differs";
    train(a, buf_a, 50);
    train(b, buf_b, 50);
    ASSERT_EQ(a.networks().size(), expected_network_count(config));
    EXPECT_EQ(differing_networks(a, b), 0);
    EXPECT_EQ(a.log_alpha(), b.log_alpha());
    EXPECT_EQ(a.num_updates(), 50);
    EXPECT_EQ(b.num_updates(), 50);
    EXPECT_EQ(a.save_state(), b.save_state());
    // Training moved every network (so the comparison above compares something).
    Learner fresh(config);
    EXPECT_EQ(differing_networks(a, fresh), static_cast<int>(expected_network_count(config)));
    if (config.entropy) {
      EXPECT_NE(a.log_alpha(), 0.0f);
    }
  }
}

// The batch is cut into slices per thread; the mathematics must not change.
// Compares the statistics of the first updates, which see the same
// parameters up to rounding, between 1 and 2 threads.
TEST_P(PerPreset, ThreadCountDoesNotChangeTheUpdate) {
  LearnerConfig one = small_config(GetParam(), 17);
  LearnerConfig two = one;
  two.threads = 2;
  Learner a(one), b(two);
  ASSERT_EQ(differing_networks(a, b), 0);
  ReplayBuffer buf_a = make_buffer(5), buf_b = make_buffer(5);
  Batch<float> batch_a, batch_b;
  for (int k = 0; k < 3; ++k) {
    buf_a.sample(kBatch, batch_a);
    buf_b.sample(kBatch, batch_b);
    const UpdateStats<float> sa = a.update(batch_a);
    const UpdateStats<float> sb = b.update(batch_b);
    EXPECT_NEAR(sa.critic_loss, sb.critic_loss, 1e-4f * std::abs(sa.critic_loss) + 1e-6f) << k;
    EXPECT_NEAR(sa.mean_target, sb.mean_target, 1e-4f * std::abs(sa.mean_target) + 1e-6f) << k;
    EXPECT_NEAR(sa.actor_loss, sb.actor_loss, 1e-4f * std::abs(sa.actor_loss) + 1e-6f) << k;
    EXPECT_NEAR(sa.mean_log_prob, sb.mean_log_prob, 1e-4f * std::abs(sa.mean_log_prob) + 1e-6f) << k;
    EXPECT_EQ(sa.policy_updated, sb.policy_updated);
  }
  EXPECT_NEAR(a.log_alpha(), b.log_alpha(), 1e-6f);
}

TEST_P(PerPreset, OtherSeedGivesOtherNetworks) {
  const LearnerConfig config = small_config(GetParam(), 17);
  LearnerConfig other = config;
  other.seed = 18;
  Learner a(config), b(other);
  EXPECT_EQ(differing_networks(a, b), static_cast<int>(expected_network_count(config)));
  ReplayBuffer buf_a = make_buffer(5), buf_b = make_buffer(5);
  train(a, buf_a, 50);
  train(b, buf_b, 50);
  EXPECT_EQ(differing_networks(a, b), static_cast<int>(expected_network_count(config)));
  // Same learner seed, other batches: the critics end up elsewhere too.
  Learner c(config);
  ReplayBuffer buf_c = make_buffer(6);
  train(c, buf_c, 50);
  EXPECT_GT(differing_networks(a, c), 0);
}

// ---------------------------------------------------------------------------
// (d) State serialisation.
// ---------------------------------------------------------------------------

TEST_P(PerPreset, SaveLoadStateContinuesBitForBit) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    LearnerConfig config = small_config(GetParam(), 21);
    config.threads = threads;
    Learner a(config);
    ReplayBuffer buf = make_buffer(8);
    train(a, buf, 20);
    const std::vector<uint8_t> state = a.save_state();

    LearnerConfig other_seed = config;
    other_seed.seed = 12345;
    Learner b(other_seed);
    ASSERT_GT(differing_networks(a, b), 0);
    b.load_state(state);
    EXPECT_EQ(b.num_updates(), 20);
    EXPECT_EQ(differing_networks(a, b), 0);
    EXPECT_EQ(b.log_alpha(), a.log_alpha());
    EXPECT_EQ(b.save_state(), state);

    Batch<float> batch;
    for (int k = 0; k < 10; ++k) {
      buf.sample(kBatch, batch);
      const UpdateStats<float> sa = a.update(batch);
      const UpdateStats<float> sb = b.update(batch);
      EXPECT_EQ(sa.critic_loss, sb.critic_loss) << k;
      EXPECT_EQ(sa.actor_loss, sb.actor_loss) << k;
      EXPECT_EQ(sa.mean_target, sb.mean_target) << k;
      EXPECT_EQ(sa.policy_updated, sb.policy_updated) << k;
    }
    EXPECT_EQ(differing_networks(a, b), 0);
    EXPECT_EQ(a.log_alpha(), b.log_alpha());
    if (config.entropy) {
      EXPECT_NE(a.log_alpha(), 0.0f);
    }
    EXPECT_EQ(a.num_updates(), 30);
    EXPECT_EQ(b.num_updates(), 30);

    // act(), deterministic and stochastic (the generator is part of the state).
    Random r(4);
    for (int k = 0; k < 20; ++k) {
      float obs[kObs], act_a[kAct], act_b[kAct];
      for (float& x : obs) x = static_cast<float>(r.uniform(-1, 1));
      const bool deterministic = k % 3 == 0;
      a.act(obs, act_a, deterministic);
      b.act(obs, act_b, deterministic);
      for (int j = 0; j < kAct; ++j) EXPECT_EQ(act_a[j], act_b[j]) << "call " << k << " dim " << j;
    }
    EXPECT_EQ(a.save_state(), b.save_state());
  }
}

// save()/load() on a stream shared with other data (as in a checkpoint) read
// exactly their own bytes.
TEST_P(PerPreset, SaveLoadWithinALargerStream) {
  const LearnerConfig config = small_config(GetParam(), 3);
  Learner a(config);
  ReplayBuffer buf = make_buffer(8);
  train(a, buf, 5);
  ByteWriter w;
  w.put<uint32_t>(0x12345678u);
  a.save(w);
  w.put<uint32_t>(0xdeadbeefu);
  LearnerConfig other = config;
  other.seed = 4;
  Learner b(other);
  ByteReader in(w.bytes());
  EXPECT_EQ(in.get<uint32_t>(), 0x12345678u);
  b.load(in);
  EXPECT_EQ(in.get<uint32_t>(), 0xdeadbeefu);
  EXPECT_EQ(in.remaining(), 0u);
  EXPECT_EQ(b.save_state(), a.save_state());
}

// load_state in its two halves: read_state changes nothing, adopt_state of
// what it read is load_state; a state of other shapes is not adopted.
TEST_P(PerPreset, ReadStateThenAdoptStateIsLoadState) {
  const LearnerConfig config = small_config(GetParam(), 5);
  Learner source(config);
  ReplayBuffer buf = make_buffer(8);
  train(source, buf, 7);
  const std::vector<uint8_t> bytes = source.save_state();
  LearnerConfig other_seed = config;
  other_seed.seed = 6;
  Learner a(other_seed), b(other_seed);
  const std::vector<uint8_t> before = a.save_state();
  LearnerState<float> state = a.read_state(bytes);
  EXPECT_EQ(a.save_state(), before);
  a.adopt_state(std::move(state));
  b.load_state(bytes);
  EXPECT_EQ(a.save_state(), bytes);
  EXPECT_EQ(b.save_state(), bytes);

  LearnerConfig wider = config;
  wider.hidden = {32, 33};
  wider.sale_hidden = 33;  // SALE's networks do not read hidden
  Learner c(wider);
  EXPECT_THROW(a.adopt_state(c.read_state(c.save_state())), std::invalid_argument);
  EXPECT_EQ(a.save_state(), bytes);
}

TEST_P(PerPreset, SaveStateIsAFunctionOfTheState) {
  Learner a(small_config(GetParam()));
  EXPECT_EQ(a.save_state(), a.save_state());
  ReplayBuffer buf = make_buffer(8);
  const std::vector<uint8_t> s0 = a.save_state();
  train(a, buf, 1);
  EXPECT_NE(a.save_state(), s0);
}

void expect_load_refused(Learner& learner, const std::vector<uint8_t>& bytes, const std::string& what,
                         const std::vector<std::string>& message_parts = {}) {
  SCOPED_TRACE(what);
  const std::vector<uint8_t> before = learner.save_state();
  const int64_t updates = learner.num_updates();
  try {
    learner.load_state(bytes);
    ADD_FAILURE() << "load_state accepted " << what;
  } catch (const std::exception& e) {
    for (const std::string& part : message_parts) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "'" << part << "' not in: " << e.what();
    }
  }
  EXPECT_EQ(learner.num_updates(), updates);
  EXPECT_EQ(learner.save_state(), before) << "a refused load changed the learner";
}

TEST_P(PerPreset, LoadStateRefusesOtherPresets) {
  Learner learner(small_config(GetParam()));
  ReplayBuffer buf = make_buffer(8);
  train(learner, buf, 3);
  for (const std::string& other : LearnerConfig::preset_names()) {
    if (other == GetParam()) continue;
    Learner source(small_config(other));
    train(source, buf, 2);
    expect_load_refused(learner, source.save_state(), "state of preset " + other, {other, GetParam()});
  }
}

TEST_P(PerPreset, LoadStateRefusesOtherSizes) {
  const LearnerConfig config = small_config(GetParam());
  Learner learner(config);
  ReplayBuffer buf = make_buffer(8);
  train(learner, buf, 3);
  {
    LearnerConfig c = config;
    c.obs_dim = kObs + 1;
    expect_load_refused(learner, Learner(c).save_state(), "obs_dim + 1");
  }
  {
    LearnerConfig c = config;
    c.act_dim = kAct + 1;
    c.target_entropy = -(kAct + 1);
    expect_load_refused(learner, Learner(c).save_state(), "act_dim + 1");
  }
  {
    LearnerConfig c = config;
    c.hidden = {32, 16};
    expect_load_refused(learner, Learner(c).save_state(), "hidden {32, 16}",
                        {"hidden layers 32,16, this learner 32,32", "hidden=32,16"});
  }
  {
    LearnerConfig c = config;
    c.hidden = {32};
    expect_load_refused(learner, Learner(c).save_state(), "hidden {32}");
  }
  {
    LearnerConfig c = config;
    c.hidden = {32, 32, 32};
    expect_load_refused(learner, Learner(c).save_state(), "hidden {32, 32, 32}");
  }
}

TEST_P(PerPreset, LoadStateRefusesTruncatedGarbageAndTrailingBytes) {
  const LearnerConfig config = small_config(GetParam());
  Learner learner(config);
  ReplayBuffer buf = make_buffer(8);
  train(learner, buf, 3);
  LearnerConfig other_seed = config;
  other_seed.seed = 77;
  Learner source(other_seed);
  train(source, buf, 5);
  const std::vector<uint8_t> good = source.save_state();
  ASSERT_GT(good.size(), 100u);

  for (size_t keep : {size_t(0), size_t(4), size_t(8), size_t(30), good.size() / 3, good.size() / 2,
                      good.size() - 9, good.size() - 1}) {
    expect_load_refused(learner, std::vector<uint8_t>(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(keep)),
                        "the first " + std::to_string(keep) + " of " + std::to_string(good.size()) + " bytes");
  }
  {
    std::vector<uint8_t> garbage(good.size());
    Random r(5);
    for (auto& x : garbage) x = static_cast<uint8_t>(r.next_u64());
    expect_load_refused(learner, garbage, "random bytes");
    expect_load_refused(learner, std::vector<uint8_t>(good.size(), 0), "zero bytes");
    std::vector<uint8_t> bad_magic = good;
    bad_magic[0] ^= 0xff;
    expect_load_refused(learner, bad_magic, "bad magic");
  }
  for (size_t extra : {size_t(1), size_t(8), size_t(1000)}) {
    std::vector<uint8_t> longer = good;
    longer.insert(longer.end(), extra, uint8_t(0));
    expect_load_refused(learner, longer, std::to_string(extra) + " trailing bytes");
  }
  // The good state itself still loads.
  EXPECT_NO_THROW(learner.load_state(good));
  EXPECT_EQ(learner.save_state(), good);
}

// A state holding a NaN or an infinity in a network or in log-alpha (or a
// log-alpha whose temperature overflows) is refused, naming the network.
TEST_P(PerPreset, LoadStateRefusesNonFiniteValuesNamingTheNetwork) {
  const LearnerConfig config = small_config(GetParam());
  Learner learner(config);
  ReplayBuffer buf = make_buffer(8);
  train(learner, buf, 3);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    std::string what;
    void (*spoil)(Learner&, float, float);
    std::vector<std::string> parts;
  };
  std::vector<Case> cases = {
      {"critic 2", [](Learner& l, float n, float) { l.critics().critic(1).edit_parameters().values()(7) = n; },
       {"critic 2 parameters", "NaN", "index 7"}},
      {"target critic 1", [](Learner& l, float, float i) { l.critics().target(0).edit_parameters().values()(0) = -i; },
       {"target critic 1 parameters", "-inf"}},
      {"actor", [](Learner& l, float, float i) { l.actor_network().edit_parameters().values()(3) = i; },
       {"actor parameters", "+inf"}},
  };
  if (config.entropy) {
    cases.push_back({"log_alpha NaN", [](Learner& l, float n, float) { set_log_alpha(l, n); }, {"log_alpha"}});
    cases.push_back({"log_alpha 1000", [](Learner& l, float, float) { set_log_alpha(l, 1000.0); }, {"log_alpha"}});
  }
  if (config.actor_target) {
    cases.push_back({"actor target",
                     [](Learner& l, float n, float) { l.actor_target_network()->edit_parameters().values()(1) = n; },
                     {"actor target parameters", "NaN"}});
  }
  if (learner.sale_model() != nullptr) {
    // SALE's networks, part by part, and its encoders.
    cases = {
        {"critic 2 body",
         [](Learner& l, float n, float) { l.sale_model()->critic(1).body().edit_parameters().values()(7) = n; },
         {"critic 2 body parameters", "NaN", "index 7"}},
        {"target critic 1 head",
         [](Learner& l, float, float i) { l.sale_model()->critic_target(0).head().edit_parameters().values()(0) = -i; },
         {"target critic 1 head parameters", "-inf"}},
        {"actor head", [](Learner& l, float, float i) { l.sale_model()->actor().head().edit_parameters().values()(3) = i; },
         {"actor head parameters", "+inf"}},
        {"encoder f", [](Learner& l, float n, float) { l.sale_model()->encoder().f().edit_parameters().values()(2) = n; },
         {"encoder f parameters", "NaN"}},
        {"fixed target encoder g",
         [](Learner& l, float n, float) { l.sale_model()->fixed_target_encoder().g().edit_parameters().values()(5) = n; },
         {"fixed target encoder g parameters", "NaN"}},
    };
    if (config.actor_target) {
      cases.push_back(
          {"actor target body",
           [](Learner& l, float n, float) { l.sale_model()->actor_target()->body().edit_parameters().values()(1) = n; },
           {"actor target body parameters", "NaN"}});
    }
  }
  for (const Case& c : cases) {
    Learner source(config);
    train(source, buf, 2);
    c.spoil(source, nan, inf);
    expect_load_refused(learner, source.save_state(), c.what, c.parts);
  }
}

// Format 1 ("OPACLRN1": no precision byte) is what the builds before commit
// 0b159ef wrote: the builds of 30 of the 58 runs under results/runs (their
// config.yaml name 5d43594, e8fdb57, 4e524cb, 3c5a160 or d2b8c74), whose
// checkpoints (results/**/checkpoint.bin, kept out of git) scripts/
// run_experiments.py resumes. It loads as fp32.
// test/data/learner_state_v1_opac_mean.bin (3320 bytes) is the state the
// learner of commit d2b8c74 (the last to write format 1) wrote, built from
// `git archive d2b8c74` with this program:
//   LearnerConfig c = LearnerConfig::preset_config("opac_mean", 3, 2);
//   c.hidden = {4, 3}; c.batch_size = 4; c.seed = 11;
//   Learner learner(c);
//   Random r(5);
//   Batch<float> b;  // obs, action, next_obs: 4 columns of r.uniform(-1, 1), column by column
//   for (int k = 0; k < 3; ++k) {
//     fill(b.obs, 3); fill(b.action, 2); fill(b.next_obs, 3);
//     for (int j = 0; j < 4; ++j) { b.reward(j) = r.uniform(-1, 1); b.done(j) = j == 3; }
//     learner.update(b);
//   }
//   write learner.save_state() to the file
// It printed: updates 3, log_alpha -0x1.33ae96p-11, actor parameter 0
// -0x1.a948cap-3, critic 1 parameter 0 0x1.48ec26p-2.
LearnerConfig format1_fixture_config() {
  LearnerConfig c = LearnerConfig::preset_config("opac_mean", 3, 2);
  c.hidden = {4, 3};
  c.batch_size = 4;
  c.actor_lr = 3e-4;  // opac_mean's of that commit
  c.critic_lr = 3e-4;
  c.seed = 99;  // not the fixture's 11, so that the load has to replace every network
  return c;
}

std::vector<uint8_t> format1_fixture() {
  const std::string path = std::string(OPAC_TEST_DATA_DIR) + "/learner_state_v1_opac_mean.bin";
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    ADD_FAILURE() << "cannot open " << path;
    return {};
  }
  std::vector<uint8_t> bytes;
  uint8_t chunk[4096];
  size_t n;
  while ((n = std::fread(chunk, 1, sizeof(chunk), f)) > 0) bytes.insert(bytes.end(), chunk, chunk + n);
  std::fclose(f);
  return bytes;
}

TEST(LearnerStateFormat1, LoadsAsFp32WithEveryFieldAsWritten) {
  const std::vector<uint8_t> v1 = format1_fixture();
  ASSERT_EQ(v1.size(), 3320u);
  ASSERT_EQ(std::string(v1.begin(), v1.begin() + 8), "OPACLRN1");
  Learner learner(format1_fixture_config());
  learner.load_state(v1);
  EXPECT_EQ(learner.load_note(), "");
  EXPECT_EQ(learner.num_updates(), 3);
  EXPECT_EQ(learner.log_alpha(), -0x1.33ae96p-11f);
  EXPECT_EQ(learner.actor_network().parameters()(0), -0x1.a948cap-3f);
  EXPECT_EQ(learner.critics().critic(0).parameters()(0), 0x1.48ec26p-2f);
  // Format 2 is format 1 with its own magic and the precision byte (0: fp32)
  // after the scalar size, so saving it again gives every byte back.
  std::vector<uint8_t> v2 = v1;
  std::memcpy(v2.data(), "OPACLRN2", 8);
  v2.insert(v2.begin() + 12, uint8_t{0});
  // Format 3 is format 2 with its own magic and the representation byte (0:
  // none) after the actor target's: magic, scalar size, precision, preset,
  // obs_dim, act_dim, hidden, num_critics, actor kind, actor target.
  const LearnerConfig fixture = format1_fixture_config();
  std::vector<uint8_t> v3 = v2;
  std::memcpy(v3.data(), "OPACLRN3", 8);
  const size_t representation_at =
      8 + 4 + 1 + (8 + fixture.preset.size()) + 4 + 4 + (8 + 4 * fixture.hidden.size()) + 4 + 1 + 1;
  v3.insert(v3.begin() + static_cast<std::ptrdiff_t>(representation_at), uint8_t{0});
  EXPECT_EQ(learner.save_state(), v3);
  // And it trains on from there as the same state written in format 2 does.
  Learner again(format1_fixture_config());
  again.load_state(v2);
  ReplayBuffer buf = make_buffer(3, 3, 2, 50);
  Batch<float> batch;
  for (int k = 0; k < 3; ++k) {
    buf.sample(4, batch);
    learner.update(batch);
    again.update(batch);
  }
  EXPECT_EQ(learner.save_state(), again.save_state());
}

TEST(LearnerStateFormat1, LoadsIntoABf16LearnerWithANote) {
  if (!bf16::support().ok) GTEST_SKIP() << bf16::support().reason;
  LearnerConfig config = format1_fixture_config();
  config.precision = Precision::kBf16;
  Learner learner(config);
  learner.load_state(format1_fixture());
  EXPECT_EQ(learner.num_updates(), 3);
  EXPECT_NE(learner.load_note().find("trained in fp32 and continues in bf16"), std::string::npos) << learner.load_note();
}

TEST(LearnerStateFormat1, IsCheckedAsFormat2Is) {
  const std::vector<uint8_t> v1 = format1_fixture();
  ASSERT_FALSE(v1.empty());
  Learner learner(format1_fixture_config());
  expect_load_refused(learner, std::vector<uint8_t>(v1.begin(), v1.end() - 1), "format 1, its last byte cut off");
  std::vector<uint8_t> trailing = v1;
  trailing.push_back(0);
  expect_load_refused(learner, trailing, "format 1 and a byte more", {"trailing bytes"});
  LearnerConfig sac = LearnerConfig::preset_config("sac", 3, 2);
  sac.hidden = {4, 3};
  sac.batch_size = 4;
  Learner other(sac);
  expect_load_refused(other, v1, "format 1 of opac_mean into sac", {"opac_mean", "sac"});
}

// ---------------------------------------------------------------------------
// (d2) Divergence: a step that meets a NaN or an infinity is not taken.
// ---------------------------------------------------------------------------

// The parameters of every network, concatenated.
std::vector<float> all_parameters(const Learner& learner) {
  std::vector<float> all;
  for (const Mlp<float>* net : learner.networks()) {
    all.insert(all.end(), net->parameters().data(), net->parameters().data() + net->parameters().size());
  }
  return all;
}

// Rewards of 1e38 (finite in float, but their squared errors are not): the
// first update stops in the critic loss, naming a critic, and no network moves.
TEST_P(PerPreset, HugeRewardsStopTheUpdateInTheCriticLossTouchingNoNetwork) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    LearnerConfig config = small_config(GetParam());
    config.threads = threads;
    Learner learner(config);
    ReplayBuffer sane = make_buffer(8);
    train(learner, sane, 3);
    ReplayBuffer huge(kObs, kAct, 100, 3);
    const std::vector<float> s(kObs, 0.1f), a(kAct, 0.2f);
    for (int i = 0; i < 100; ++i) huge.add(s.data(), a.data(), 1e38f, s.data(), false, false);
    Batch<float> batch;
    huge.sample(kBatch, batch);
    const std::vector<float> before = all_parameters(learner);
    try {
      learner.update(batch);
      ADD_FAILURE() << "no divergence";
    } catch (const DivergenceError& e) {
      EXPECT_EQ(e.network(), "critic 1") << e.what();
      EXPECT_NE(std::string(e.what()).find("critic 1: its loss is +inf"), std::string::npos) << e.what();
    }
    EXPECT_EQ(all_parameters(learner), before);
    EXPECT_EQ(learner.num_updates(), 3);
  }
}

// An absurd actor learning rate: the actor's parameters reach 1e30 in its
// first step, its outputs overflow after, and the update that meets them
// names the actor (or its target) before anything becomes NaN.
TEST(Divergence, AbsurdActorLearningRateNamesTheActor) {
  for (const std::string preset : {"opac_mean", "sac"}) {
    SCOPED_TRACE(preset);
    LearnerConfig config = small_config(preset);
    config.actor_lr = 1e30;
    Learner learner(config);
    ReplayBuffer buf = make_buffer(8);
    Batch<float> batch;
    std::string network, message;
    int updates = 0;
    for (; updates < 20 && network.empty(); ++updates) {
      buf.sample(kBatch, batch);
      try {
        learner.update(batch);
      } catch (const DivergenceError& e) {
        network = e.network();
        message = e.what();
      }
    }
    EXPECT_TRUE(network == "actor" || network == "actor target") << message;
    for (float x : all_parameters(learner)) ASSERT_TRUE(std::isfinite(x)) << message;
  }
}

// ---------------------------------------------------------------------------
// (e) No allocation in a steady update step.
// ---------------------------------------------------------------------------

// Counts the allocations of 20 updates (and, separately, of the 20 samples
// feeding them) after 3 warm-up updates.
void expect_no_allocation_after_warm_up(LearnerConfig config, int obs_dim, int act_dim) {
  Learner learner(config);
  ReplayBuffer buf = make_buffer(8, obs_dim, act_dim, 1000);
  Batch<float> batch;
  for (int k = 0; k < 3; ++k) {
    buf.sample(config.batch_size, batch);
    learner.update(batch);
  }
  long update_news = 0, update_mallocs = 0, sample_news = 0, sample_mallocs = 0, blas_mallocs = 0;
  alloc_count::traces_left.store(6);
  for (int k = 0; k < 20; ++k) {
    {
      alloc_count::Scope scope;
      buf.sample(config.batch_size, batch);
      scope.stop();
      sample_news += scope.news();
      sample_mallocs += scope.mallocs();
    }
    {
      alloc_count::Scope scope;
      learner.update(batch);
      scope.stop();
      update_news += scope.news();
      update_mallocs += scope.mallocs();
      blas_mallocs += scope.blas_mallocs();
    }
  }
  ::testing::Test::RecordProperty("openblas_own_allocations", std::to_string(blas_mallocs));
  EXPECT_EQ(learner.num_updates(), 23);
  EXPECT_EQ(update_news, 0) << "operator new calls in 20 updates (backtraces on stderr)";
  EXPECT_EQ(update_mallocs, 0) << "malloc-family calls in 20 updates (backtraces on stderr)";
  EXPECT_EQ(sample_news, 0) << "operator new calls in 20 samples";
  EXPECT_EQ(sample_mallocs, 0) << "malloc-family calls in 20 samples";
}

// Small networks, one learner thread.
TEST_P(PerPreset, UpdateDoesNotAllocateAfterWarmUpSmall) {
  SKIP_IF_ALLOCATIONS_UNCOUNTED();
  expect_no_allocation_after_warm_up(small_config(GetParam()), kObs, kAct);
}

// Walker2d sizes (obs 17, act 6, each preset's network and batch) with the
// default configuration (threads = 1) and OpenBLAS's default thread count
// (one per core, as at process start): the products are large enough for
// OpenBLAS to run them on its own threads.
TEST_P(PerPreset, UpdateDoesNotAllocateAfterWarmUpWalkerSizes) {
  SKIP_IF_ALLOCATIONS_UNCOUNTED();
  LearnerConfig config = LearnerConfig::preset_config(GetParam(), 17, 6);
  config.seed = 5;
  // An earlier multi-threaded learner may have pinned OpenBLAS to one thread.
  set_blas_threads(initial_blas_threads);
  expect_no_allocation_after_warm_up(config, 17, 6);
}

// Walker2d sizes with two learner threads (OpenBLAS pinned to one).
TEST_P(PerPreset, UpdateDoesNotAllocateAfterWarmUpWalkerSizesTwoThreads) {
  SKIP_IF_ALLOCATIONS_UNCOUNTED();
  LearnerConfig config = LearnerConfig::preset_config(GetParam(), 17, 6);
  config.seed = 5;
  config.threads = 2;
  expect_no_allocation_after_warm_up(config, 17, 6);
}

// precision bf16 at Walker2d sizes, with one and two learner threads: the
// bf16 operands, weight copies and libxsmm's kernels are set up in the
// first updates, and nothing allocates after them.
TEST_P(PerPreset, UpdateDoesNotAllocateAfterWarmUpWalkerSizesBf16) {
  if (!bf16::support().ok) GTEST_SKIP() << bf16::support().reason;
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    LearnerConfig config = LearnerConfig::preset_config(GetParam(), 17, 6);
    config.seed = 5;
    config.threads = threads;
    config.precision = Precision::kBf16;
    expect_no_allocation_after_warm_up(config, 17, 6);
  }
}

// Bit-exact determinism also where OpenBLAS runs its own threads (learner
// threads = 1, OpenBLAS default) and with two learner threads.
TEST_P(PerPreset, SameSeedGivesBitIdenticalNetworksAtWalkerSizes) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    LearnerConfig config = LearnerConfig::preset_config(GetParam(), 17, 6);
    config.seed = 9;
    config.threads = threads;
    if (threads == 1) set_blas_threads(initial_blas_threads);
    Learner a(config), b(config);
    ReplayBuffer buf_a = make_buffer(5, 17, 6, 1000), buf_b = make_buffer(5, 17, 6, 1000);
    train(a, buf_a, 8);
    train(b, buf_b, 8);
    EXPECT_EQ(differing_networks(a, b), 0);
    EXPECT_EQ(a.save_state(), b.save_state());
  }
}

// The counter itself works (so that zero above means something).
TEST(AllocationCounter, SeesNewAndMallocAndEigen) {
  SKIP_IF_ALLOCATIONS_UNCOUNTED();
  alloc_count::Scope scope(0);
  int* p = new int(3);
  std::vector<double>* v = new std::vector<double>(100);
  void* m = std::malloc(64);
  Eigen::MatrixXf big(50, 50);
  big.setZero();
  scope.stop();
  EXPECT_GE(scope.news(), 2);
  EXPECT_GE(scope.mallocs(), 4);  // 2 behind operator new, malloc, Eigen
  // Only allocations called from inside libopenblas are set apart: it was
  // found, and none of the above came from it.
  EXPECT_LT(alloc_count::blas_range.begin, alloc_count::blas_range.end) << "libopenblas not found among the loaded objects";
  EXPECT_FALSE(alloc_count::blas_range.contains(reinterpret_cast<const void*>(&alloc_count::locate_blas)));
  EXPECT_EQ(scope.blas_mallocs(), 0);
  // Eigen's allocations inside the library (not only in this file) are seen:
  // an Mlp allocates its parameter and gradient vectors with malloc.
  {
    alloc_count::Scope in_library(0);
    Mlp<float> net({10, 10});
    in_library.stop();
    EXPECT_GE(in_library.mallocs() - in_library.news(), 2);
  }
  delete p;
  delete v;
  std::free(m);
  EXPECT_EQ(big.sum(), 0.0f);
}

// ---------------------------------------------------------------------------
// (f) act().
// ---------------------------------------------------------------------------

TEST_P(PerPreset, ActionsStayInTheBox) {
  Learner learner(small_config(GetParam()));
  Random r(11);
  for (int k = 0; k < 300; ++k) {
    float obs[kObs], action[kAct];
    // Include huge observations, which saturate tanh.
    const double scale = k % 10 == 0 ? 1000.0 : 3.0;
    for (float& x : obs) x = static_cast<float>(r.uniform(-scale, scale));
    for (bool deterministic : {true, false}) {
      learner.act(obs, action, deterministic);
      for (int j = 0; j < kAct; ++j) {
        EXPECT_TRUE(std::isfinite(action[j]));
        EXPECT_GE(action[j], -1.0f);
        EXPECT_LE(action[j], 1.0f);
      }
    }
  }
}

TEST_P(PerPreset, DeterministicActIsRepeatableStochasticIsNot) {
  Learner learner(small_config(GetParam()));
  ReplayBuffer buf = make_buffer(8);
  train(learner, buf, 4);
  const float obs[kObs] = {0.3f, -0.2f, 0.9f, -0.7f, 0.05f};
  float first[kAct], again[kAct];
  learner.act(obs, first, true);
  for (int k = 0; k < 5; ++k) {
    learner.act(obs, again, false);  // stochastic calls in between do not matter
    learner.act(obs, again, true);
    for (int j = 0; j < kAct; ++j) EXPECT_EQ(again[j], first[j]);
  }
  // Stochastic actions differ from call to call and from the deterministic one.
  std::vector<std::vector<float>> samples;
  for (int k = 0; k < 10; ++k) {
    float a[kAct];
    learner.act(obs, a, false);
    samples.emplace_back(a, a + kAct);
  }
  int distinct_pairs = 0, differ_from_mean = 0;
  for (size_t k = 0; k < samples.size(); ++k) {
    differ_from_mean += samples[k][0] != first[0] || samples[k][1] != first[1];
    for (size_t l = k + 1; l < samples.size(); ++l) distinct_pairs += samples[k] != samples[l];
  }
  EXPECT_EQ(distinct_pairs, 45);
  EXPECT_EQ(differ_from_mean, 10);
  // Different observations give different deterministic actions.
  const float obs2[kObs] = {-0.8f, 0.6f, -0.1f, 0.4f, 0.9f};
  float other[kAct];
  learner.act(obs2, other, true);
  EXPECT_TRUE(other[0] != first[0] || other[1] != first[1]);
}

TEST_P(PerPreset, DeterministicActDoesNotDrawFromTheGenerator) {
  // Evaluation episodes between training steps must not shift the training
  // run's random stream.
  const LearnerConfig config = small_config(GetParam());
  Learner a(config), b(config);
  const float obs[kObs] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f};
  float x[kAct], y[kAct];
  for (int k = 0; k < 7; ++k) a.act(obs, x, true);
  a.act(obs, x, false);
  b.act(obs, y, false);
  for (int j = 0; j < kAct; ++j) EXPECT_EQ(x[j], y[j]);
  EXPECT_EQ(a.save_state(), b.save_state());
}

}  // namespace
}  // namespace opac

int main(int argc, char** argv) {
  // Load libgcc's unwinder now, so that the first backtrace taken while
  // counting does not allocate.
  void* frames[4];
  backtrace(frames, 4);
  alloc_count::locate_blas();
  opac::initial_blas_threads = opac::blas_threads();
  std::printf("OpenBLAS threads at start: %d\n", opac::initial_blas_threads);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
