// A task spec's randomisation (src/sim/randomization.cpp), its history
// terms (src/sim/observation_history.cpp) and URDF position actuators
// (src/sim/spec_model.cpp), on Hopper's model and the example arm.
//
//   ModelTerms    each term changes exactly the model quantity it names,
//                 within its range; a reset restores the nominal model first
//   Determinism   same seed, same episode; another seed, another; the six
//                 tasks (which randomise nothing) are unchanged
//   Latency       the control applied is the one of k steps before
//   Noise         observation noise and encoder offsets, step by step
//   Push          velocity impulses and forces at their times
//   History       the last k frames, newest first
//   BadTerms      a bad term gets the spec's line, and nothing is built
//   Position      URDF position actuators: MuJoCo's position servo
//   Resume        a resumed randomised run equals an uninterrupted one
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core_test_support.hpp"
#include "opac/sim/mujoco_task.hpp"
#include "opac/sim/task_registry.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

using opac_test::contains;

// Hopper's spec with extra top-level text (`randomize:` ...) and extra
// observation keys on its two terms.
std::string hopper_spec(const std::string& extra, const std::string& position_keys = "",
                        const std::string& velocity_keys = "", const std::string& more_observation = "") {
  return "name: hopper_test\n"
         "model: hopper.xml\n"
         "frame_skip: 4\n"
         "episode_limit: 1000\n"
         "reset_noise:\n"
         "  - {joints: all, position: {uniform: 0.005}, velocity: {uniform: 0.005}}\n"
         "observation:\n"
         "  - {term: joint_positions, joints: all, exclude_root: [x]" + position_keys + "}\n"
         "  - {term: joint_velocities, joints: all, clip: 10" + velocity_keys + "}\n" + more_observation +
         "reward:\n"
         "  - {term: velocity, of: {joint: rootx}, weight: 1}\n"
         "  - {term: alive, weight: 1}\n"
         "termination:\n"
         "  - {term: non_finite_state}\n" +
         extra;
}

std::unique_ptr<MujocoTask> task_of(const std::string& text, bool randomize = true, int episode_limit = 0) {
  TaskOptions options;
  options.randomize = randomize;
  options.episode_limit = episode_limit;
  return std::make_unique<MujocoTask>(task_spec_from_text(text, ""), options);
}

// The model quantities randomisation may touch, by name.
std::map<std::string, std::vector<double>> quantities(const mjModel* m) {
  auto copy = [](const mjtNum* p, int n) { return std::vector<double>(p, p + n); };
  return {{"body_mass", copy(m->body_mass, m->nbody)},
          {"body_inertia", copy(m->body_inertia, 3 * m->nbody)},
          {"body_ipos", copy(m->body_ipos, 3 * m->nbody)},
          {"geom_friction", copy(m->geom_friction, 3 * m->ngeom)},
          {"dof_damping", copy(m->dof_damping, m->nv)},
          {"dof_armature", copy(m->dof_armature, m->nv)},
          {"dof_frictionloss", copy(m->dof_frictionloss, m->nv)},
          {"actuator_gainprm", copy(m->actuator_gainprm, mjNGAIN * m->nu)},
          {"actuator_biasprm", copy(m->actuator_biasprm, mjNBIAS * m->nu)}};
}

struct ModelCase {
  std::string term;                 // the randomize item
  std::set<std::string> changes;    // the quantities it may change
  double low, high;                 // the ratio (or offset) range
  bool offset;
};

// For each changed value: its ratio to (or offset from) the nominal value
// lies in [low, high]; every other quantity is exactly nominal.
void expect_only(const ModelCase& c, const mjModel* nominal, const mjModel* drawn) {
  const auto a = quantities(nominal), b = quantities(drawn);
  bool changed = false;
  for (const auto& [name, values] : a) {
    const std::vector<double>& now = b.at(name);
    for (size_t i = 0; i < values.size(); ++i) {
      if (!c.changes.count(name)) {
        EXPECT_EQ(now[i], values[i]) << c.term << " changed " << name << "[" << i << "]";
        continue;
      }
      if (now[i] == values[i]) continue;
      changed = true;
      if (c.offset) {
        EXPECT_GE(now[i] - values[i], c.low - 1e-12) << name << "[" << i << "]";
        EXPECT_LE(now[i] - values[i], c.high + 1e-12) << name << "[" << i << "]";
      } else {
        EXPECT_GE(now[i] / values[i], c.low - 1e-12) << name << "[" << i << "]";
        EXPECT_LE(now[i] / values[i], c.high + 1e-12) << name << "[" << i << "]";
      }
    }
  }
  EXPECT_TRUE(changed) << c.term << " changed nothing";
}

TEST(ModelTerms, EachChangesExactlyItsQuantityWithinItsRange) {
  const std::vector<ModelCase> cases = {
      {"{term: body_mass, bodies: all, scale: [0.5, 1.5]}", {"body_mass", "body_inertia"}, 0.5, 1.5, false},
      {"{term: body_mass, bodies: [thigh], scale: [2, 3]}", {"body_mass", "body_inertia"}, 2, 3, false},
      {"{term: body_com, bodies: [torso], offset: [-0.05, 0.05]}", {"body_ipos"}, -0.05, 0.05, true},
      {"{term: friction, geoms: all, scale: [0.5, 0.9]}", {"geom_friction"}, 0.5, 0.9, false},
      {"{term: joint_damping, joints: all, scale: [1.5, 2]}", {"dof_damping"}, 1.5, 2, false},
      {"{term: joint_armature, joints: [thigh_joint, leg_joint], scale: [1.5, 2]}", {"dof_armature"}, 1.5, 2, false},
      {"{term: actuator_gain, actuators: all, scale: [0.6, 0.8]}", {"actuator_gainprm", "actuator_biasprm"}, 0.6, 0.8, false},
  };
  auto nominal = task_of(hopper_spec(""));
  for (const ModelCase& c : cases) {
    SCOPED_TRACE(c.term);
    auto t = task_of(hopper_spec("randomize:\n  - " + c.term + "\n"));
    for (uint64_t seed : {1, 2, 3}) {
      t->reset(seed);
      expect_only(c, nominal->model(), t->model());
    }
  }
}

TEST(ModelTerms, ASharedTermDrawsOneValueForEveryObject) {
  auto nominal = task_of(hopper_spec(""));
  auto each = task_of(hopper_spec("randomize:\n  - {term: body_mass, bodies: all, scale: [0.5, 1.5]}\n"));
  auto shared = task_of(hopper_spec("randomize:\n  - {term: body_mass, bodies: all, scale: [0.5, 1.5], shared: true}\n"));
  for (uint64_t seed : {1, 2, 3}) {
    each->reset(seed);
    shared->reset(seed);
    std::set<double> ratios_each, ratios_shared;
    for (int b = 1; b < nominal->model()->nbody; ++b) {
      ratios_each.insert(each->model()->body_mass[b] / nominal->model()->body_mass[b]);
      ratios_shared.insert(shared->model()->body_mass[b] / nominal->model()->body_mass[b]);
    }
    EXPECT_EQ(ratios_each.size(), 4u);
    ASSERT_EQ(ratios_shared.size(), 1u);
    EXPECT_GE(*ratios_shared.begin(), 0.5);
    EXPECT_LE(*ratios_shared.begin(), 1.5);
  }
}

TEST(ModelTerms, FrictionComponentsOnTheirOwn) {
  auto nominal = task_of(hopper_spec(""));
  auto t = task_of(hopper_spec("randomize:\n  - {term: friction, geoms: [floor], scale: [2, 2], components: [rolling]}\n"));
  t->reset(4);
  const int floor = mj_name2id(t->model(), mjOBJ_GEOM, "floor");
  ASSERT_GE(floor, 0);
  for (int g = 0; g < t->model()->ngeom; ++g)
    for (int k = 0; k < 3; ++k) {
      const double want = nominal->model()->geom_friction[3 * g + k] * (g == floor && k == 2 ? 2.0 : 1.0);
      EXPECT_EQ(t->model()->geom_friction[3 * g + k], want) << g << " " << k;
    }
}

TEST(ModelTerms, EachResetStartsFromTheNominalModel) {
  auto nominal = task_of(hopper_spec(""));
  auto t = task_of(hopper_spec("randomize:\n  - {term: body_mass, bodies: all, scale: [2, 2]}\n"));
  for (uint64_t seed : {1, 2, 3, 4}) {
    t->reset(seed);
    for (int b = 1; b < t->model()->nbody; ++b) EXPECT_EQ(t->model()->body_mass[b], 2 * nominal->model()->body_mass[b]);
  }
  // The derived constants follow the drawn masses.
  EXPECT_NEAR(t->model()->body_subtreemass[1], 2 * nominal->model()->body_subtreemass[1], 1e-9);
  // Without randomisation the same spec is the nominal model.
  auto off = task_of(hopper_spec("randomize:\n  - {term: body_mass, bodies: all, scale: [2, 2]}\n"), false);
  off->reset(1);
  EXPECT_EQ(quantities(off->model()), quantities(nominal->model()));
}

TEST(ModelTerms, AnIntervalTermIsDrawnAgainInTheEpisode) {
  auto t = task_of(hopper_spec("randomize:\n  - {term: body_mass, bodies: [torso], scale: [0.5, 1.5], interval: 0.04}\n"));
  t->reset(3);
  const int torso = mj_name2id(t->model(), mjOBJ_BODY, "torso");
  std::vector<double> masses = {t->model()->body_mass[torso]};
  const std::vector<double> zero(3, 0.0);
  // dt = 0.008 s: the term is drawn again every 5 steps.
  for (int k = 0; k < 20; ++k) {
    t->step(zero);
    masses.push_back(t->model()->body_mass[torso]);
  }
  std::set<double> distinct(masses.begin(), masses.end());
  EXPECT_EQ(distinct.size(), 4u);
  for (int k = 1; k <= 20; ++k) {
    // Step k ran at time 0.008 (k - 1): a draw before it when that is a multiple of 0.04.
    const bool drawn = (k - 1) % 5 == 0 && k > 1;
    if (!drawn) {
      EXPECT_EQ(masses[static_cast<size_t>(k)], masses[static_cast<size_t>(k - 1)]) << k;
    }
  }
}

// ---------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------

const char* kEverything =
    "randomize:\n"
    "  - {term: body_mass, bodies: all, scale: [0.7, 1.3]}\n"
    "  - {term: friction, geoms: all, scale: [0.7, 1.3]}\n"
    "  - {term: joint_damping, joints: all, scale: [0.5, 1.5], interval: 0.5}\n"
    "  - {term: action_latency, periods: [0, 2]}\n"
    "  - {term: joint_offset, joints: all, range: [-0.02, 0.02]}\n"
    "  - {term: push, body: torso, velocity: [0.5, 0.5, 0.5], interval: [0.1, 0.3]}\n";

// An episode of fixed actions: every observation and reward.
std::vector<double> trajectory(MujocoTask& t, uint64_t seed, int steps = 150) {
  std::vector<double> out = t.reset(seed);
  for (int k = 0; k < steps; ++k) {
    const std::vector<double> a = {std::sin(0.1 * k), std::cos(0.13 * k), 0.5 * std::sin(0.07 * k)};
    const StepResult r = t.step(a);
    out.insert(out.end(), t.observation().begin(), t.observation().end());
    out.push_back(r.reward);
    if (r.done()) break;
  }
  return out;
}

TEST(Determinism, SameSeedSameEpisodeOtherSeedAnother) {
  const std::string text = hopper_spec(kEverything, ", noise: {normal: 0.01}", ", noise: {uniform: 0.1}");
  auto a = task_of(text), b = task_of(text);
  EXPECT_EQ(trajectory(*a, 11), trajectory(*b, 11));
  EXPECT_EQ(trajectory(*a, 11), trajectory(*a, 11));  // and again after other draws
  EXPECT_NE(trajectory(*a, 11), trajectory(*a, 12));
}

TEST(Determinism, TheSixTasksAreUnchangedByTheMachinery) {
  for (const char* name : {"walker2d", "hopper", "half_cheetah", "ant", "humanoid", "inverted_pendulum"}) {
    SCOPED_TRACE(name);
    auto plain = make_task(name), randomized = make_task(name, "", 0, true);
    for (uint64_t seed : {0, 5}) {
      std::vector<double> x = plain->reset(seed), y = randomized->reset(seed);
      EXPECT_EQ(x, y);
      const int n = plain->info().act_dim;
      for (int k = 0; k < 60; ++k) {
        std::vector<double> a(static_cast<size_t>(n));
        for (int i = 0; i < n; ++i) a[static_cast<size_t>(i)] = std::sin(0.3 * k + i);
        const StepResult r = plain->step(a), s = randomized->step(a);
        ASSERT_EQ(r.reward, s.reward);
        ASSERT_EQ(plain->observation(), randomized->observation());
        if (r.done()) break;
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Latency
// ---------------------------------------------------------------------------

std::vector<double> ctrl_of(const MujocoTask& t) {
  return std::vector<double>(t.data()->ctrl, t.data()->ctrl + t.model()->nu);
}

TEST(Latency, TheControlAppliedIsTheOneOfKStepsBefore) {
  for (int k : {0, 1, 3}) {
    SCOPED_TRACE(k);
    auto t = task_of(hopper_spec("randomize:\n  - {term: action_latency, periods: [" + std::to_string(k) + ", " +
                                 std::to_string(k) + "]}\n"));
    auto nominal = task_of(hopper_spec(""));
    t->reset(2);
    nominal->reset(2);
    EXPECT_EQ(t->action_latency(), k);
    std::vector<std::vector<double>> sent;
    for (int step = 0; step < 8; ++step) {
      const std::vector<double> a = {0.1 * step, -0.05 * step, 0.02 * step + 0.1};
      nominal->step(a);
      sent.push_back(ctrl_of(*nominal));  // the control of a, undelayed
      t->step(a);
      const std::vector<double> applied = ctrl_of(*t);
      if (step < k) {
        EXPECT_EQ(applied, std::vector<double>(3, 0.0)) << "step " << step << ": motors hold at zero";
      } else {
        EXPECT_EQ(applied, sent[static_cast<size_t>(step - k)]) << "step " << step;
      }
    }
  }
}

TEST(Latency, DrawnPerEpisodeOverItsWholeRange) {
  auto t = task_of(hopper_spec("randomize:\n  - {term: action_latency, periods: [1, 3]}\n"));
  std::map<int, int> seen;
  for (uint64_t seed = 0; seed < 60; ++seed) {
    t->reset(seed);
    ++seen[t->action_latency()];
  }
  EXPECT_EQ(seen.size(), 3u);
  EXPECT_GT(seen[1], 5);
  EXPECT_GT(seen[3], 5);
  EXPECT_EQ(seen.count(0), 0u);
}

// ---------------------------------------------------------------------------
// Noise and encoder offsets
// ---------------------------------------------------------------------------

// Per step and observation index: the randomised observation minus the
// nominal one, along the same episode (noise does not move the robot).
std::vector<std::vector<double>> observation_errors(const std::string& text, uint64_t seed, int steps) {
  auto t = task_of(text), nominal = task_of(text, false);
  std::vector<std::vector<double>> out;
  auto diff = [&] {
    std::vector<double> d(t->observation().size());
    for (size_t i = 0; i < d.size(); ++i) d[i] = t->observation()[i] - nominal->observation()[i];
    out.push_back(d);
  };
  t->reset(seed);
  nominal->reset(seed);
  diff();
  for (int k = 0; k < steps; ++k) {
    const std::vector<double> a = {0.2, -0.1, 0.05};
    const StepResult r = t->step(a);
    nominal->step(a);
    diff();
    if (r.done()) {
      t->reset(seed + 1000 + k);
      nominal->reset(seed + 1000 + k);
      diff();
    }
  }
  return out;
}

TEST(Noise, NormalAndUniformNoiseAsSpecifiedPerTerm) {
  // Positions (5 values): normal 0.05; velocities (6): uniform 0.2.
  const auto errors = observation_errors(hopper_spec("", ", noise: {normal: 0.05}", ", noise: {uniform: 0.2}"), 3, 400);
  double sum = 0, sq = 0, usq = 0;
  size_t n = 0, un = 0;
  for (const auto& e : errors) {
    ASSERT_EQ(e.size(), 11u);
    for (size_t i = 0; i < 5; ++i) {
      sum += e[i];
      sq += e[i] * e[i];
      ++n;
    }
    for (size_t i = 5; i < 11; ++i) {
      EXPECT_LE(std::abs(e[i]), 0.2 + 1e-12);
      usq += e[i] * e[i];
      ++un;
    }
  }
  const double mean = sum / n, sd = std::sqrt(sq / n);
  EXPECT_LT(std::abs(mean), 4 * 0.05 / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(sd, 0.05, 0.05 * 0.06);                       // n > 2000: a few percent
  EXPECT_NEAR(std::sqrt(usq / un), 0.2 / std::sqrt(3.0), 0.2 / std::sqrt(3.0) * 0.06);
}

TEST(Noise, NoneWithoutRandomisationAndNoneOnUnnoisedTerms) {
  const auto errors = observation_errors(hopper_spec("", ", noise: {normal: 0.05}"), 4, 50);
  for (const auto& e : errors)
    for (size_t i = 5; i < 11; ++i) EXPECT_EQ(e[i], 0.0);
  auto off = task_of(hopper_spec("", ", noise: {normal: 0.05}"), false), plain = task_of(hopper_spec(""), false);
  EXPECT_EQ(trajectory(*off, 4), trajectory(*plain, 4));
}

TEST(Noise, AnEncoderOffsetIsConstantPerEpisodeOnItsJointOnly) {
  const auto errors = observation_errors(
      hopper_spec("randomize:\n  - {term: joint_offset, joints: [thigh_joint], range: [-0.1, 0.1]}\n"), 5, 30);
  // Positions: rootz, rooty, thigh_joint, leg_joint, foot_joint.
  const double offset = errors.front()[2];
  EXPECT_NE(offset, 0.0);
  EXPECT_LE(std::abs(offset), 0.1);
  for (const auto& e : errors) {
    for (size_t i = 0; i < e.size(); ++i) {
      if (i == 2) {
        EXPECT_NEAR(e[i], offset, 1e-12);
      } else {
        EXPECT_EQ(e[i], 0.0) << i;
      }
    }
    if (&e != &errors.front() && std::abs(e[2] - offset) > 1e-12) break;  // a new episode, a new offset
  }
}

// ---------------------------------------------------------------------------
// Pushes
// ---------------------------------------------------------------------------

TEST(Push, AVelocityImpulseAtItsTimeAndNotBefore) {
  // dt 0.008 s; a push every 0.04 s: before the step at time 0.04 (the 6th).
  auto t = task_of(hopper_spec("randomize:\n  - {term: push, body: torso, velocity: [1, 0, 1], interval: 0.04}\n"));
  auto nominal = task_of(hopper_spec(""));
  t->reset(6);
  nominal->reset(6);
  const std::vector<double> zero(3, 0.0);
  for (int k = 0; k < 5; ++k) {
    t->step(zero);
    nominal->step(zero);
    ASSERT_EQ(t->observation(), nominal->observation()) << "step " << k;
  }
  t->step(zero);
  nominal->step(zero);
  // The root's x and z velocities (observation 5, 6) jumped.
  const double dx = t->observation()[5] - nominal->observation()[5], dz = t->observation()[6] - nominal->observation()[6];
  EXPECT_GT(std::abs(dx) + std::abs(dz), 0.05);
  EXPECT_LT(std::abs(dx), 1.5);
}

TEST(Push, AForceIsHeldForItsDurationThenReleased) {
  auto t = task_of(
      hopper_spec("randomize:\n  - {term: push, body: torso, force: [50, 0, 50], interval: 0.04, duration: 0.016}\n"));
  t->reset(7);
  const int torso = mj_name2id(t->model(), mjOBJ_BODY, "torso");
  const std::vector<double> zero(3, 0.0);
  std::vector<bool> pushed;
  for (int k = 0; k < 12; ++k) {
    t->step(zero);
    const double* f = t->data()->xfrc_applied + 6 * torso;
    pushed.push_back(f[0] != 0 || f[2] != 0);
    EXPECT_LE(std::abs(f[0]), 50.0);
  }
  // Steps at times 0.04 and 0.048 carry it; 0.056 does not; again at 0.08.
  const std::vector<bool> want = {false, false, false, false, false, true, true, false, false, false, true, true};
  EXPECT_EQ(pushed, want);
}

// ---------------------------------------------------------------------------
// History
// ---------------------------------------------------------------------------

TEST(History, TheLastKFramesNewestFirst) {
  const std::string text = hopper_spec("", "", "", "  - {term: history, of: [joint_positions, action], length: 3}\n");
  auto t = task_of(text, false);
  ASSERT_EQ(t->info().obs_dim, 11 + 3 * (5 + 3));
  std::vector<std::vector<double>> positions, actions;
  auto frame = [](const std::vector<double>& obs, int k) {
    const size_t at = 11 + static_cast<size_t>(k) * 8;
    return std::vector<double>(obs.begin() + at, obs.begin() + at + 8);
  };
  const std::vector<double> first = t->reset(1);
  std::vector<double> f0(first.begin(), first.begin() + 5);
  f0.insert(f0.end(), 3, 0.0);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(frame(first, k), f0) << "after reset, frame " << k;
  positions.push_back(std::vector<double>(first.begin(), first.begin() + 5));
  for (int step = 0; step < 6; ++step) {
    const std::vector<double> a = {0.1 * step, -0.2, 0.3};
    actions.push_back(a);
    t->step(a);
    const std::vector<double>& obs = t->observation();
    for (int k = 0; k < 3; ++k) {
      const int at = step - k;  // frame k: the positions seen before step `at` and its action
      std::vector<double> want = at >= 0 ? positions[static_cast<size_t>(at)] : positions[0];
      const std::vector<double> act = at >= 0 ? actions[static_cast<size_t>(at)] : std::vector<double>(3, 0.0);
      want.insert(want.end(), act.begin(), act.end());
      EXPECT_EQ(frame(obs, k), want) << "step " << step << ", frame " << k;
    }
    positions.push_back(std::vector<double>(obs.begin(), obs.begin() + 5));
  }
}

TEST(History, HoldsTheNoisyValuesThePolicySaw) {
  const std::string text =
      hopper_spec("", ", noise: {normal: 0.1}", "", "  - {term: history, of: [joint_positions], length: 1}\n");
  auto t = task_of(text);
  std::vector<double> before = t->reset(2);
  for (int step = 0; step < 5; ++step) {
    t->step({0, 0, 0});
    const std::vector<double>& obs = t->observation();
    EXPECT_EQ(std::vector<double>(obs.begin() + 11, obs.begin() + 16), std::vector<double>(before.begin(), before.begin() + 5));
    before = obs;
  }
}

// ---------------------------------------------------------------------------
// Bad terms
// ---------------------------------------------------------------------------

void expect_refused(const std::string& randomize, const std::vector<std::string>& parts, int line,
                    const std::string& position_keys = "", const std::string& more_observation = "") {
  const std::string text = hopper_spec(randomize, position_keys, "", more_observation);
  try {
    task_of(text);
    ADD_FAILURE() << "accepted: " << randomize << position_keys << more_observation;
  } catch (const TaskSpecError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "<task spec>:" + std::to_string(line) + ":")) << what;
    for (const auto& p : parts) EXPECT_TRUE(contains(what, p)) << what << " lacks " << p;
  }
}

TEST(BadTerms, EachGetsTheSpecsLine) {
  // hopper_spec's `randomize:` items start at line 15.
  expect_refused("randomize:\n  - {term: body_mass, bodies: [nose], scale: [0.5, 1.5]}\n", {"unknown body 'nose'", "torso"}, 16);
  expect_refused("randomize:\n  - {term: body_mass, bodies: all, scale: [1.5, 0.5]}\n", {"low must not exceed high"}, 16);
  expect_refused("randomize:\n  - {term: friction, geoms: all, scale: [-0.5, 1]}\n", {"must not be negative"}, 16);
  expect_refused("randomize:\n  - {term: mass, bodies: all, scale: [1, 1]}\n", {"unknown randomize term 'mass'", "body_mass"}, 16);
  expect_refused("randomize:\n  - {term: body_mass, bodies: all, scale: [1, 1], sclae: 2}\n", {"unknown key 'sclae'"}, 16);
  expect_refused("randomize:\n  - {term: actuator_kp, actuators: all, scale: [1, 2]}\n", {"not one"}, 16);
  expect_refused("randomize:\n  - {term: action_latency, periods: [2, 1]}\n", {"0 <= low <= high"}, 16);
  expect_refused("randomize:\n  - {term: action_latency, periods: [0, 1.5]}\n", {"whole numbers"}, 16);
  expect_refused("randomize:\n  - {term: push, body: world, velocity: [1, 0, 0], interval: 1}\n", {"world body"}, 16);
  expect_refused("randomize:\n  - {term: push, body: torso, velocity: [1, 0, 0], interval: -1}\n", {"positive"}, 16);
  expect_refused("randomize:\n  - {term: push, body: torso, force: [1, 0, 0], interval: 1, duration: 2}\n", {"at most its interval"}, 16);
  expect_refused("randomize:\n  - {term: joint_offset, joints: [rootx], range: [0, 0.1]}\n", {"in no joint_positions term"}, 16);
  expect_refused("randomize:\n  - {term: body_mass, bodies: all, scale: [.nan, 1]}\n", {"finite"}, 16);
  expect_refused("randomize:\n  - {term: body_mass, bodies: all, scale: [1, 1], interval: 0}\n", {"positive number of seconds"}, 16);
  expect_refused("", {"a noise scale"}, 8, ", noise: {normal: -1}");
  expect_refused("", {"noise is {uniform: scale} or {normal: scale}"}, 8, ", noise: {normal: 1, uniform: 1}");
  expect_refused("", {"no observation term above is called 'nope'", "joint_positions"}, 10, "",
                 "  - {term: history, of: [nope], length: 2}\n");
  expect_refused("", {"'length' must be 1 to 1000"}, 10, "", "  - {term: history, of: [action], length: 0}\n");
}

// ---------------------------------------------------------------------------
// Position actuators (URDF)
// ---------------------------------------------------------------------------

std::string arm_spec(const std::string& actuators) {
  const std::string urdf = std::string(OPAC_TEST_DATA_DIR) + "/../../examples/reacher_arm/two_link_arm.urdf";
  return "name: arm_test\nmodel: " + urdf + "\nurdf:\n  base: fixed\n  actuators:\n" + actuators +
         "control_period: 0.02\nepisode_limit: 200\n"
         "observation:\n  - {term: joint_positions, joints: all}\n  - {term: joint_velocities, joints: all}\n"
         "reward:\n  - {term: control_cost, weight: -1}\n";
}

TEST(Position, APositionActuatorIsMuJoCosPositionServo) {
  auto t = task_of(arm_spec("    - {joint: shoulder, type: position, kp: 8, kv: 0.4}\n"
                            "    - {joint: elbow, type: position, kp: 4, kv: 0.2, ctrl_range: [-1, 1]}\n"),
                   false);
  const mjModel* m = t->model();
  ASSERT_EQ(m->nu, 2);
  EXPECT_EQ(m->actuator_gainprm[0], 8);
  EXPECT_EQ(m->actuator_biastype[0], mjBIAS_AFFINE);
  EXPECT_EQ(m->actuator_biasprm[1], -8);
  EXPECT_EQ(m->actuator_biasprm[2], -0.4);
  // The target ranges: the URDF's joint limits, or ctrl_range.
  EXPECT_EQ(t->info().ctrl_low[0], -3.1);
  EXPECT_EQ(t->info().ctrl_high[0], 3.1);
  EXPECT_EQ(t->info().ctrl_high[1], 1);
  // The URDF's effort limits bound the force.
  EXPECT_EQ(m->actuator_forcelimited[0], 1);
  EXPECT_EQ(m->actuator_forcerange[1], 1.0);
  EXPECT_EQ(t->position_actuator_joints(), (std::vector<int>{mj_name2id(m, mjOBJ_JOINT, "shoulder"),
                                                             mj_name2id(m, mjOBJ_JOINT, "elbow")}));
  // Held at a target, each joint settles there: action 0.5 is 1.55 rad, 0.5 rad.
  t->reset(0);
  for (int k = 0; k < 200 && !t->episode_over(); ++k) t->step({0.5, 0.5});
  EXPECT_NEAR(t->data()->qpos[m->jnt_qposadr[0]], 1.55, 0.05);
  EXPECT_NEAR(t->data()->qpos[m->jnt_qposadr[1]], 0.5, 0.05);
  // hold_control is where the joints are.
  const std::vector<double> hold = t->hold_control(t->data());
  EXPECT_EQ(hold[0], t->data()->qpos[m->jnt_qposadr[0]]);
  // Motors stay motors.
  auto motors = task_of(arm_spec("    - {joint: shoulder}\n    - {joint: elbow, type: motor, gear: 2}\n"), false);
  EXPECT_EQ(motors->position_actuator_joints(), (std::vector<int>{-1, -1}));
  EXPECT_EQ(motors->hold_control(motors->data()), (std::vector<double>{0, 0}));
}

TEST(Position, KpAndKvScalesAndTheLatencyQueueHoldsThePosition) {
  const std::string actuators = "    - {joint: shoulder, type: position, kp: 8, kv: 0.4}\n"
                                "    - {joint: elbow, type: position, kp: 4}\n";
  std::string text = arm_spec(actuators) +
                     "randomize:\n  - {term: actuator_kp, actuators: [shoulder], scale: [2, 2]}\n"
                     "  - {term: actuator_kv, actuators: all, scale: [3, 3]}\n"
                     "  - {term: action_latency, periods: [2, 2]}\n"
                     "reset_noise:\n  - {joints: all, position: {uniform: 0.3}}\n";
  auto t = task_of(text);
  t->reset(3);
  const mjModel* m = t->model();
  EXPECT_EQ(m->actuator_gainprm[0], 16);
  EXPECT_EQ(m->actuator_biasprm[1], -16);
  EXPECT_NEAR(m->actuator_biasprm[2], -1.2, 1e-12);
  EXPECT_EQ(m->actuator_gainprm[mjNGAIN], 4);
  const double q0 = t->data()->qpos[m->jnt_qposadr[0]];
  t->step({1, 1});
  // Under latency the servo holds where the episode started, not at 0.
  EXPECT_EQ(t->data()->ctrl[0], q0);
  EXPECT_THROW(task_of(arm_spec("    - {joint: shoulder, type: position}\n")), TaskSpecError);
  EXPECT_THROW(task_of(arm_spec("    - {joint: shoulder, type: position, kp: 1, gear: 2}\n")), TaskSpecError);
  EXPECT_THROW(task_of(arm_spec("    - {joint: shoulder, type: servo, kp: 1}\n")), TaskSpecError);
}

// ---------------------------------------------------------------------------
// The shipped robust variants
// ---------------------------------------------------------------------------

TEST(ShippedVariants, TheRobustSpecsCompileRandomiseAndKeepTheirNominalTask) {
  const std::string root = std::string(OPAC_TEST_DATA_DIR) + "/../..";
  struct Variant {
    std::string path, nominal;
    int obs_dim, latency_high;
  };
  for (const Variant& v : {Variant{root + "/config/tasks/robust/hopper.yaml", "hopper", 17, 1},
                           Variant{root + "/config/tasks/robust/hopper_shared.yaml", "hopper", 17, 1},
                           Variant{root + "/examples/reacher_arm/reach_robust.yaml", "", 14, 2}}) {
    SCOPED_TRACE(v.path);
    TaskOptions on;
    on.randomize = true;
    MujocoTask t(read_task_spec(v.path), on);
    EXPECT_EQ(t.info().obs_dim, v.obs_dim);
    std::set<int> latencies;
    for (uint64_t seed = 0; seed < 30; ++seed) {
      t.reset(seed);
      latencies.insert(t.action_latency());
      for (int k = 0; k < 5 && !t.episode_over(); ++k) t.step(std::vector<double>(static_cast<size_t>(t.info().act_dim), 0.1));
    }
    EXPECT_EQ(*latencies.rbegin(), v.latency_high);
    EXPECT_EQ(*latencies.begin(), 0);
    if (v.nominal.empty()) continue;
    // Without randomisation, the variant's physics are its nominal task's.
    MujocoTask plain(read_task_spec(v.path));
    auto nominal = make_task(v.nominal);
    plain.reset(3);
    nominal->reset(3);
    for (int k = 0; k < 50; ++k) {
      const std::vector<double> a = {0.3, -0.2, 0.1};
      ASSERT_EQ(plain.step(a).reward, nominal->step(a).reward) << k;
      ASSERT_EQ(std::vector<double>(plain.observation().begin(), plain.observation().begin() + 11), nominal->observation());
      if (nominal->episode_over()) break;
    }
  }
}

// ---------------------------------------------------------------------------
// Resume
// ---------------------------------------------------------------------------

TEST(Resume, ARandomisedRunResumedAtAnEpisodeEndEqualsAnUninterruptedOne) {
  const std::string text = hopper_spec(kEverything, ", noise: {normal: 0.01}", "",
                                       "  - {term: history, of: [action], length: 2}\n");
  auto rig = [&](double progress_interval_s = 1e9) {
    // Short episodes, so that one ends soon after the stop request.
    auto train = task_of(text, true, 60), eval = task_of(text, false, 60);
    opac::TrainerConfig config = opac_test::small_config(3);
    config.progress_interval_s = progress_interval_s;
    config.total_steps = 500;
    config.eval_interval = 250;
    LearnerConfig learner = LearnerConfig::preset_config("opac_mean", train->info().obs_dim, train->info().act_dim);
    learner.hidden = {32, 32};
    learner.batch_size = 32;
    learner.threads = 1;
    return std::make_unique<opac_test::Rig>(config, learner, std::move(train), std::move(eval));
  };
  auto straight = rig();
  ASSERT_EQ((*straight)->train(0), 500);

  opac_test::TempDir dir;
  auto first = rig(1e-9);
  Trainer& t = **first;
  t.set_progress_callback([&](const TrainerProgress& p) {
    if (p.training && p.step >= 237) t.request_stop_at_episode_end();
  });
  ASSERT_GT(t.train(0), 0);
  ASSERT_LT(t.step(), 500);
  t.save_checkpoint(dir.file("run.bin"), true);
  auto resumed = rig();
  (*resumed)->load_checkpoint(dir.file("run.bin"));
  ASSERT_EQ((*resumed)->train(0), 500 - t.step());
  EXPECT_EQ((*resumed)->learner().save_state(), (*straight)->learner().save_state());
  EXPECT_EQ((*resumed)->progress().episodes, (*straight)->progress().episodes);
  EXPECT_EQ((*resumed)->progress().last_episode_return, (*straight)->progress().last_episode_return);
}

}  // namespace
}  // namespace opac
