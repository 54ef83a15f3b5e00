// Task specs (src/sim, docs/tasks.md).
//
//   SixTasks        each spec of config/tasks/ against the task class it
//                   replaced (test/gym_reference_tasks.*): the same figures,
//                   and bit for bit the same observations, rewards,
//                   terminations and resets over 1,000 steps of fixed actions
//   Terms           terms the six do not use: body and site positions in the
//                   base frame, previous action, targets, tolerance, upright,
//                   distance, control_period
//   BadSpecs        malformed YAML, unknown keys, terms and names: each error
//                   names the file, the line, the unknown name and the names
//                   that exist
//   Urdf            a URDF with the spec's actuators (ranges from its effort
//                   limits), a free base, every link kept as a body; a
//                   misspelt joint is an error listing the URDF's joints
//   ExampleArm      examples/reacher_arm (a URDF and its spec) learns: the
//                   evaluation return rises over 12,000 steps
//   Registry        names, spec paths, hashes
//   Checkpoints     carry the spec (hash, file, text); a checkpoint of
//                   another spec of the same task is refused, saying why,
//                   and the trainer is left as it was
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "core_test_support.hpp"
#include "gym_reference_tasks.hpp"
#include "opac/training/checkpoint_description.hpp"
#include "opac/sim/task_registry.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

namespace fs = std::filesystem;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// The first index where two vectors differ in any bit, or -1.
int first_difference(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return 0;
  for (size_t i = 0; i < a.size(); ++i)
    if (!same_bits(a[i], b[i])) return static_cast<int>(i);
  return -1;
}

// Fixed actions: a different slow sine per actuator, beyond [-1, 1] at times
// (so that clipping is exercised).
std::vector<double> fixed_action(int step, int act_dim) {
  std::vector<double> a(act_dim);
  for (int i = 0; i < act_dim; ++i) a[i] = 1.2 * std::sin(0.05 * step + 0.7 * i);
  return a;
}

class SixTasks : public ::testing::TestWithParam<std::string> {};

TEST_P(SixTasks, FiguresAreThoseOfTheTaskClass) {
  auto spec = make_task(GetParam());
  auto ref = gym_reference::make_reference_task(GetParam());
  const EnvironmentInfo &a = spec->info(), &b = ref->info();
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.obs_dim, b.obs_dim);
  EXPECT_EQ(a.act_dim, b.act_dim);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.episode_limit, b.episode_limit);
  EXPECT_EQ(a.ctrl_low, b.ctrl_low);
  EXPECT_EQ(a.ctrl_high, b.ctrl_high);
  EXPECT_EQ(a.joint_names, b.joint_names);
  EXPECT_EQ(a.actuator_names, b.actuator_names);
  EXPECT_EQ(spec->frame_skip(), ref->frame_skip());
  EXPECT_EQ(a.spec_hash.size(), 16u);
}

TEST_P(SixTasks, BitForBitTheTaskClassOverAThousandSteps) {
  auto spec = make_task(GetParam());
  auto ref = gym_reference::make_reference_task(GetParam());
  uint64_t seed = 11;
  ASSERT_EQ(first_difference(spec->reset(seed), ref->reset(seed)), -1) << "first observation";
  int episodes = 1, terminals = 0;
  for (int t = 0; t < 1000; ++t) {
    const std::vector<double> a = fixed_action(t, spec->info().act_dim);
    const StepResult x = spec->step(a), y = ref->step(a);
    ASSERT_TRUE(same_bits(x.reward, y.reward)) << "step " << t << ": reward " << x.reward << " vs " << y.reward;
    ASSERT_EQ(x.terminal, y.terminal) << "step " << t;
    ASSERT_EQ(x.truncated, y.truncated) << "step " << t;
    const int diff = first_difference(spec->observation(), ref->observation());
    ASSERT_EQ(diff, -1) << "step " << t << ": observation[" << diff << "] " << spec->observation()[std::max(diff, 0)]
                        << " vs " << ref->observation()[std::max(diff, 0)];
    if (x.done()) {
      terminals += x.terminal;
      ++seed;
      ++episodes;
      ASSERT_EQ(first_difference(spec->reset(seed), ref->reset(seed)), -1) << "reset " << seed;
    }
  }
  RecordProperty("episodes", episodes);
  RecordProperty("terminal_episodes", terminals);
}

TEST_P(SixTasks, TerminalStatesAgreeOnRandomStates) {
  // States around the reset state, some far outside the healthy ranges.
  auto spec = make_task(GetParam());
  auto ref = gym_reference::make_reference_task(GetParam());
  spec->reset(1);
  ref->reset(1);
  const mjModel* m = spec->model();
  Random rng(5);
  int terminal = 0;
  for (int k = 0; k < 300; ++k) {
    std::vector<double> q(spec->data()->qpos, spec->data()->qpos + m->nq), v(m->nv);
    const double scale = k % 3 == 0 ? 0.05 : k % 3 == 1 ? 0.5 : 150.0;
    for (double& x : q) x += rng.uniform(-scale, scale);
    for (double& x : v) x = rng.uniform(-scale, scale);
    spec->set_state(q, v);
    ref->set_state(q, v);
    ASSERT_EQ(spec->terminal_state(), ref->terminal_state()) << "state " << k;
    ASSERT_EQ(first_difference(spec->observation(), ref->observation()), -1) << "state " << k;
    terminal += spec->terminal_state();
  }
  if (GetParam() != "half_cheetah") {
    EXPECT_GT(terminal, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Specs, SixTasks,
                         ::testing::Values("walker2d", "hopper", "half_cheetah", "ant", "humanoid", "inverted_pendulum"));

// ---------------------------------------------------------------------------
// Writing specs in a test folder
// ---------------------------------------------------------------------------

class SpecFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "opac_specs_XXXXXX";
    ASSERT_NE(mkdtemp(&tmpl[0]), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  // The message of the TaskSpecError that loading the spec throws.
  std::string error_of(const std::string& text) {
    const std::string path = write("bad.yaml", text);
    try {
      make_task(path);
    } catch (const TaskSpecError& e) {
      return e.what();
    } catch (const std::exception& e) {
      return std::string("not a TaskSpecError: ") + e.what();
    }
    return "no error";
  }
  std::string model_line() const { return "model: " + model_directory() + "/walker2d.xml\n"; }
  std::string dir_;
};

std::string walker_terms() {
  return "observation:\n  - {term: joint_positions, joints: all}\n"
         "reward:\n  - {term: alive, weight: 1}\n";
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST_F(SpecFolder, UnknownJointNamesFileLineAndTheJointsThatExist) {
  const std::string e = error_of("name: w\n" + model_line() +
                                 "observation:\n"
                                 "  - {term: joint_positions, joints: all}\n"
                                 "  - {term: joint_velocities, joints: [rootx, thigh_jont]}\n"
                                 "reward:\n  - {term: alive, weight: 1}\n");
  EXPECT_TRUE(has(e, dir_ + "/bad.yaml:5: ")) << e;
  EXPECT_TRUE(has(e, "unknown joint 'thigh_jont'")) << e;
  EXPECT_TRUE(has(e, "thigh_joint")) << e;
  EXPECT_TRUE(has(e, "foot_left_joint")) << e;
}

TEST_F(SpecFolder, UnknownBodyTermKeyAndTopLevelKey) {
  std::string e = error_of("name: w\n" + model_line() + walker_terms() +
                           "termination:\n  - {term: range, of: {body_position: torsoo}, inside: [0, 1]}\n");
  EXPECT_TRUE(has(e, "bad.yaml:8: ")) << e;
  EXPECT_TRUE(has(e, "unknown body 'torsoo'") && has(e, "torso")) << e;
  e = error_of("name: w\n" + model_line() + walker_terms() + "  - {term: speed, weight: 1}\n");
  EXPECT_TRUE(has(e, "bad.yaml:7: ") && has(e, "unknown reward term 'speed'") && has(e, "velocity")) << e;
  e = error_of("name: w\n" + model_line() + walker_terms() + "  - {term: alive, wieght: 1}\n");
  EXPECT_TRUE(has(e, "unknown key 'wieght'")) << e;
  e = error_of("name: w\n" + model_line() + "frameskip: 4\n" + walker_terms());
  EXPECT_TRUE(has(e, "bad.yaml:3: ") && has(e, "unknown key 'frameskip'") && has(e, "frame_skip")) << e;
}

TEST_F(SpecFolder, MalformedYamlAndMissingPieces) {
  std::string e = error_of("name: w\nmodel: [unclosed\n");
  EXPECT_TRUE(has(e, "bad.yaml:") && has(e, "not YAML")) << e;
  e = error_of(model_line() + walker_terms());
  EXPECT_TRUE(has(e, "no 'name:'")) << e;
  e = error_of("name: w\n" + model_line() + "reward:\n  - {term: alive, weight: 1}\n");
  EXPECT_TRUE(has(e, "no observation terms")) << e;
  e = error_of("name: w\nmodel: nowhere.xml\n" + walker_terms());
  EXPECT_TRUE(has(e, "bad.yaml:2: ") && has(e, "nowhere.xml")) << e;
  e = error_of("name: w\n" + model_line() + "frame_skip: 0\n" + walker_terms());
  EXPECT_TRUE(has(e, "bad.yaml:3: ") && has(e, "frame_skip")) << e;
  e = error_of("name: w\n" + model_line() + "expect: {obs_dim: 17}\n" + walker_terms());
  EXPECT_TRUE(has(e, "gives obs_dim 9") && has(e, "expects 17")) << e;
  try {
    make_task(dir_ + "/missing.yaml");
    ADD_FAILURE() << "no error";
  } catch (const TaskSpecError& x) {
    EXPECT_TRUE(has(x.what(), "missing.yaml")) << x.what();
  }
}

TEST_F(SpecFolder, ControlPeriodMustBeWholeTimesteps) {
  auto t = make_task(write("ok.yaml", "name: w\n" + model_line() + "control_period: 0.008\n" + walker_terms()));
  EXPECT_EQ(t->frame_skip(), 4);
  const std::string e = error_of("name: w\n" + model_line() + "control_period: 0.007\n" + walker_terms());
  EXPECT_TRUE(has(e, "whole number")) << e;
}

TEST_F(SpecFolder, BaseFrameTargetsPreviousActionAndShapedRewards) {
  const std::string path = write("reach.yaml", "name: reach\n" + model_line() +
                                                   "base: torso\n"
                                                   "targets:\n  - {name: goal, low: [1, 0, 1], high: [2, 0, 1.5]}\n"
                                                   "observation:\n"
                                                   "  - {term: body_position, body: foot, frame: base}\n"
                                                   "  - {term: target_position, target: goal}\n"
                                                   "  - {term: previous_action}\n"
                                                   "reward:\n"
                                                   "  - {term: distance, from: {body: foot}, to: {target: goal}, weight: -1}\n"
                                                   "  - {term: upright, body: torso, weight: 0.5}\n"
                                                   "  - {term: tolerance, of: {body_position: torso, axis: z}, bounds: [1.2, 1.3],"
                                                   " margin: 0.5, sigmoid: gaussian, weight: 2}\n");
  auto t = make_task(path);
  ASSERT_EQ(t->info().obs_dim, 3 + 3 + 6);
  t->reset(3);
  const mjModel* m = t->model();
  const mjData* d = t->data();
  const int foot = mj_name2id(m, mjOBJ_BODY, "foot"), torso = mj_name2id(m, mjOBJ_BODY, "torso");
  const auto& goal = t->targets().at(0);
  EXPECT_GE(goal[0], 1.0);
  EXPECT_LE(goal[0], 2.0);
  EXPECT_EQ(goal[1], 0.0);
  const std::vector<double> a = {0.5, -0.5, 2.0, 0, 0, 0};
  const StepResult r = t->step(a);
  const std::vector<double>& o = t->observation();
  // The foot in the torso's frame.
  for (int i = 0; i < 3; ++i) {
    double rel = 0;
    for (int k = 0; k < 3; ++k) rel += d->xmat[9 * torso + 3 * k + i] * (d->xpos[3 * foot + k] - d->xpos[3 * torso + k]);
    EXPECT_NEAR(o[i], rel, 1e-12);
    EXPECT_EQ(o[3 + i], goal[i]);
  }
  // The previous action, clipped.
  EXPECT_EQ(o[6], 0.5);
  EXPECT_EQ(o[8], 1.0);
  // The reward from its terms.
  double dist = 0;
  for (int k = 0; k < 3; ++k) dist += (d->xpos[3 * foot + k] - goal[k]) * (d->xpos[3 * foot + k] - goal[k]);
  const double z = d->xpos[3 * torso + 2];
  const double outside = z < 1.2 ? 1.2 - z : z > 1.3 ? z - 1.3 : 0.0;
  const double tol = std::exp(-0.5 * std::pow(outside / 0.5 * std::sqrt(-2 * std::log(0.1)), 2));
  EXPECT_NEAR(r.reward, -std::sqrt(dist) + 0.5 * d->xmat[9 * torso + 8] + 2 * tol, 1e-12);
  // A target the spec does not define.
  const std::string e = error_of("name: w\n" + model_line() + "observation:\n  - {term: target_position, target: goal}\n" +
                                 "reward:\n  - {term: alive, weight: 1}\n");
  EXPECT_TRUE(has(e, "unknown target 'goal'")) << e;
}

TEST(Tolerance, IsOneInsideAndValueAtMarginAtOneMargin) {
  // A spec over InvertedPendulum whose reward is the tolerance of the cart's
  // position: set the state, read the reward of a zero step's start.
  for (const char* sigmoid : {"gaussian", "linear", "quadratic", "long_tail", "reciprocal", "hyperbolic", "tanh_squared"}) {
    SCOPED_TRACE(sigmoid);
    const std::string text = std::string("name: tol\nmodel: ") + model_directory() +
                             "/inverted_pendulum.xml\nframe_skip: 1\n"
                             "observation:\n  - {term: joint_positions, joints: all}\n"
                             "reward:\n  - {term: tolerance, of: {joint: hinge}, bounds: [-0.1, 0.1], margin: 0.2, "
                             "value_at_margin: 0.25, sigmoid: " + sigmoid + ", weight: 1}\n";
    MujocoTask t(task_spec_from_text(text, "tol.yaml"));
    t.reset(0);
    // A step from a state with the hinge at angle h and no velocity moves it
    // by almost nothing; read the reward at h inside and at one margin.
    const auto reward_at = [&](double h) {
      t.reset(0);
      t.set_state({0.0, h}, {0.0, 0.0});
      return t.step({0.0}).reward;
    };
    EXPECT_NEAR(reward_at(0.0), 1.0, 1e-12);
    EXPECT_NEAR(reward_at(0.3), 0.25, 0.02);
    EXPECT_NEAR(reward_at(-0.3), 0.25, 0.02);
    EXPECT_LT(reward_at(0.6), 0.25);
  }
}

// ---------------------------------------------------------------------------
// URDF
// ---------------------------------------------------------------------------

const char* kTwoLinkUrdf = R"(<?xml version="1.0"?>
<robot name="two_link">
  <link name="base_link">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual>
  </link>
  <link name="upper">
    <inertial><origin xyz="0 0 0.15"/><mass value="0.5"/><inertia ixx="0.004" iyy="0.004" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.02" length="0.3"/></geometry></visual>
  </link>
  <link name="lower">
    <inertial><origin xyz="0 0 0.15"/><mass value="0.3"/><inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.02" length="0.3"/></geometry></visual>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="upper"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="4" velocity="5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="2" velocity="5"/>
  </joint>
  <joint name="tip_joint" type="fixed"><parent link="lower"/><child link="tip"/><origin xyz="0 0 0.3"/></joint>
</robot>
)";

TEST_F(SpecFolder, UrdfGetsTheSpecsActuatorsAndKeepsEveryLink) {
  write("two_link.urdf", kTwoLinkUrdf);
  const std::string path = write("arm.yaml",
                                 "name: arm\nmodel: two_link.urdf\n"
                                 "urdf:\n  base: fixed\n  actuators:\n"
                                 "    - {joint: shoulder, gear: 2}\n"
                                 "    - {joint: elbow, ctrl_range: [-1, 1]}\n"
                                 "observation:\n  - {term: joint_positions, joints: all}\n"
                                 "  - {term: body_position, body: tip, frame: base}\n"
                                 "reward:\n  - {term: alive, weight: 1}\n");
  auto t = make_task(path);
  EXPECT_EQ(t->info().act_dim, 2);
  EXPECT_EQ(t->info().actuator_names, (std::vector<std::string>{"shoulder", "elbow"}));
  // The shoulder's range from its effort limit 4 over gear 2; the elbow's as given.
  EXPECT_EQ(t->info().ctrl_low, (std::vector<double>{-2, -1}));
  EXPECT_EQ(t->info().ctrl_high, (std::vector<double>{2, 1}));
  // The fixed-joint link is a body of its own (nothing fused).
  EXPECT_GE(mj_name2id(t->model(), mjOBJ_BODY, "tip"), 0);
  EXPECT_EQ(t->info().obs_dim, 2 + 3);
  t->reset(0);
  // Upright arm at rest: the tip 0.05 + 0.3 + 0.3 above the base.
  EXPECT_NEAR(t->observation()[4], 0.65, 1e-9);

  // A misspelt joint lists the URDF's movable joints.
  const std::string e = error_of("name: arm\nmodel: two_link.urdf\nurdf:\n  actuators:\n    - {joint: sholder}\n" + walker_terms());
  EXPECT_TRUE(has(e, "bad.yaml:5: ") && has(e, "unknown joint 'sholder'") && has(e, "elbow, shoulder")) << e;
  // A free base: a free joint, and its pose in the observation.
  auto free = make_task(write("free.yaml", "name: arm\nmodel: two_link.urdf\nurdf:\n  base: free\n  actuators:\n"
                                           "    - {joint: shoulder}\n    - {joint: elbow}\n" + walker_terms()));
  EXPECT_EQ(free->model()->jnt_type[0], mjJNT_FREE);
  EXPECT_EQ(free->info().obs_dim, 7 + 2);
  EXPECT_GE(mj_name2id(free->model(), mjOBJ_GEOM, "floor"), 0);
}

TEST_F(SpecFolder, EveryNumberIsFiniteOrderedAndInRangeWithItsLine) {
  struct Case {
    std::string text;  // after name and model (lines 3 on)
    int line;
    std::string part;
  };
  const std::string obs = "observation:\n  - {term: joint_positions, joints: all}\n";
  const std::vector<Case> cases = {
      {obs + "reward:\n  - {term: alive, weight: .nan}\n", 6, "finite"},
      {obs + "reward:\n  - {term: alive, weight: .inf}\n", 6, "finite"},
      {obs + "reward:\n  - {term: alive, weight: 1}\ntermination:\n  - {term: range, of: {joint: rooty}, inside: [0.2, -0.2]}\n",
       8, "low < high"},
      {obs + "reward:\n  - {term: alive, weight: 1}\ntermination:\n  - {term: range, of: {joint: rooty}, inside: [0.2, 0.2]}\n",
       8, "low < high"},
      {obs + "reward:\n  - {term: alive, weight: 1}\ntermination:\n  - {term: range, of: {joint: rooty}, inside: [null, null]}\n",
       8, "a low or a high bound"},
      {"episode_limit: -5\n" + walker_terms(), 3, "episode_limit must be at least 1"},
      {"control_period: .nan\n" + walker_terms(), 3, "finite"},
      {"reset_noise:\n  - {joints: all, position: {uniform: .inf}}\n" + walker_terms(), 4, "finite"},
      {"targets:\n  - {name: g, low: [0, 0, 1], high: [0, 0, 0]}\n" + walker_terms(), 4, "low must not exceed"},
      {"targets:\n  - {name: g, low: [0, .nan, 0], high: [0, 0, 0]}\n" + walker_terms(), 4, "finite"},
      {obs + "reward:\n  - {term: tolerance, of: {joint: rooty}, bounds: [1, 0], weight: 1}\n", 6, "low <= high"},
      {obs + "reward:\n  - {term: tolerance, of: {joint: rooty}, bounds: [0, 1], margin: -1, weight: 1}\n", 6,
       "'margin' must not be negative"},
      {obs + "reward:\n  - {term: tolerance, of: {joint: rooty}, bounds: [0, 1], value_at_margin: 1, weight: 1}\n", 6,
       "value_at_margin"},
      {"observation:\n  - {term: joint_velocities, joints: all, clip: 0}\nreward:\n  - {term: alive, weight: 1}\n", 4,
       "'clip' must be positive"},
      {obs + "reward:\n  - {term: contact_cost, bodies: all, limit: -1, weight: 1}\n", 6, "'limit' must be positive"},
      {obs + "reward:\n  - {term: alive, weight: 1}\ntermination:\n  - {term: state_bound, limit: 0}\n", 8,
       "'limit' must be positive"},
      {obs + "reward:\n  - {term: distance, from: [0, 0, .nan], to: {body: torso}, weight: 1}\n", 6, "finite"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of("name: w\n" + model_line() + c.text);
    EXPECT_TRUE(has(e, "bad.yaml:" + std::to_string(c.line) + ": ")) << c.text << "\n" << e;
    EXPECT_TRUE(has(e, c.part)) << c.text << "\n" << e;
  }
}

TEST_F(SpecFolder, AUrdfsFixedJointToAnUndefinedWorldLinkIsTheWorld) {
  std::string urdf = kTwoLinkUrdf;
  const std::string world_joint =
      "  <joint name=\"world_to_base\" type=\"fixed\"><parent link=\"world\"/><child link=\"base_link\"/>"
      "<origin xyz=\"0.1 0 0.5\" rpy=\"0 0 1.5707963267948966\"/></joint>\n</robot>";
  urdf.replace(urdf.find("</robot>"), 8, world_joint);
  write("world.urdf", urdf);
  const std::string spec = "name: arm\nmodel: world.urdf\nurdf:\n  base: fixed\n  actuators:\n"
                           "    - {joint: shoulder}\n    - {joint: elbow}\n"
                           "observation:\n  - {term: joint_positions, joints: all}\n"
                           "  - {term: body_position, body: tip}\nreward:\n  - {term: alive, weight: 1}\n";
  auto t = make_task(write("world.yaml", spec));
  t->reset(0);
  // The base where the joint put it: 0.5 up, 0.1 along x; the tip 0.65 above it.
  EXPECT_NEAR(t->observation()[2], 0.1, 1e-9);
  EXPECT_NEAR(t->observation()[4], 0.5 + 0.65, 1e-9);
  const int base = mj_name2id(t->model(), mjOBJ_BODY, "base_link");
  ASSERT_GE(base, 0);
  EXPECT_NEAR(t->data()->xquat[4 * base + 0], std::cos(0.7853981633974483), 1e-9);  // a quarter turn about z
  EXPECT_NEAR(t->data()->xquat[4 * base + 3], std::sin(0.7853981633974483), 1e-9);
  // A moving joint from the undefined world is refused, naming the joint, the link and the fix.
  std::string moving = kTwoLinkUrdf;
  moving.replace(moving.find("</robot>"), 8,
                 "  <joint name=\"slide_in\" type=\"prismatic\"><parent link=\"world\"/><child link=\"base_link\"/>"
                 "<axis xyz=\"1 0 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n</robot>");
  write("world.urdf", moving);
  try {
    make_task(write("world.yaml", spec));
    ADD_FAILURE() << "accepted";
  } catch (const TaskSpecError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(has(what, "slide_in") && has(what, "'world'") && has(what, "<link name=\"world\"/>")) << what;
  }
}

TEST_F(SpecFolder, UrdfSpecsLoadOnSeveralThreadsAtOnce) {
  // MuJoCo's parser keeps its last model in a global (mj_saveLastXML):
  // evaluation threads and the sims of one nodelet manager load at once.
  write("two_link.urdf", kTwoLinkUrdf);
  const std::string path = write("arm.yaml", "name: arm\nmodel: two_link.urdf\nurdf:\n  base: fixed\n  actuators:\n"
                                             "    - {joint: shoulder}\n    - {joint: elbow}\n" + walker_terms());
  std::vector<std::string> errors(4);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < errors.size(); ++t) {
    threads.emplace_back([&, t] {
      try {
        for (int k = 0; k < 10; ++k) {
          auto task = make_task(k % 2 == 0 ? path : "hopper");
          if (task->info().act_dim != (k % 2 == 0 ? 2 : 3)) errors[t] = "a model of another task";
        }
      } catch (const std::exception& e) {
        errors[t] = e.what();
      }
    });
  }
  for (auto& t : threads) t.join();
  for (const std::string& e : errors) EXPECT_EQ(e, "");
}

TEST(ExampleArm, LearnsToReach) {
  const std::string spec = std::string(OPAC_TEST_DATA_DIR) + "/../../examples/reacher_arm/reach.yaml";
  opac::TrainerConfig config = opac_test::small_config(3);
  config.total_steps = 12000;
  config.random_steps = 2000;
  config.eval_interval = 2000;
  config.eval_episodes = 5;
  config.value_episodes = 0;
  opac::LearnerConfig learner = opac_test::small_learner(spec, "sac", {64, 64});
  learner.batch_size = 256;
  opac_test::Rig rig(config, learner, make_task(spec), make_task(spec));
  EXPECT_EQ(rig.train_env->info().act_dim, 2);
  rig->train(0);
  const auto& evals = rig->evaluations();
  ASSERT_GE(evals.size(), 6u);
  // Measured: -84.9 at step 2,000 (no learning yet), -45.5 or -53.5 at
  // 12,000 (OpenBLAS's kernels differ by CPU, and so do the runs).
  EXPECT_GT(evals.back().mean, evals.front().mean + 20) << evals.front().mean << " -> " << evals.back().mean;
  RecordProperty("first_eval", std::to_string(evals.front().mean));
  RecordProperty("last_eval", std::to_string(evals.back().mean));
}

TEST(Registry, NamesAndPathsLoadTheSameSpec) {
  const std::vector<std::string> names = task_names();
  ASSERT_GE(names.size(), 6u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 6),
            (std::vector<std::string>{"walker2d", "hopper", "half_cheetah", "ant", "humanoid", "inverted_pendulum"}));
  auto by_name = make_task("hopper");
  auto by_path = make_task(task_directory() + "/hopper.yaml");
  EXPECT_EQ(by_name->info().spec_hash, by_path->info().spec_hash);
  EXPECT_EQ(by_name->info().spec_hash, fnv1a64_hex(by_name->spec().text));
  EXPECT_NE(by_name->info().spec_hash, make_task("walker2d")->info().spec_hash);
  EXPECT_TRUE(is_task_spec_path("examples/arm.yaml"));
  EXPECT_TRUE(is_task_spec_path("arm.yml"));
  EXPECT_FALSE(is_task_spec_path("walker2d"));
}

TEST(Checkpoints, CarryTheSpecAndAreRefusedOnAnotherSpecOfTheTask) {
  opac_test::TempDir dir;
  const std::string shipped = task_directory() + "/inverted_pendulum.yaml";
  TaskSpec spec = read_task_spec(shipped);
  // The same task name and model, one term changed.
  std::string text = spec.text;
  const std::string alive = "{term: alive, weight: 1}";
  ASSERT_NE(text.find(alive), std::string::npos);
  text.replace(text.find(alive), alive.size(), "{term: alive, weight: 2}");
  const std::string other_path = dir.path() + "/inverted_pendulum.yaml";
  std::ofstream(other_path) << text;
  std::ofstream(dir.path() + "/inverted_pendulum.xml") << std::ifstream(model_directory() + "/inverted_pendulum.xml").rdbuf();

  opac::TrainerConfig config = opac_test::small_config();
  config.total_steps = 150;
  opac_test::Rig original(config, opac_test::small_learner());
  original->train(0);
  const std::string file = dir.path() + "/run.ckpt";
  original->save_checkpoint(file, false);
  const std::string json = describe_checkpoint_json(file);
  EXPECT_TRUE(has(json, original.train_env->info().spec_hash)) << json;

  // The same spec loads.
  opac_test::Rig same(opac_test::small_config(), opac_test::small_learner());
  EXPECT_NO_THROW(same->load_checkpoint(file));
  EXPECT_EQ(same->step(), 150);
  // Another spec of the task is refused and changes nothing.
  opac_test::Rig other(opac_test::small_config(), opac_test::small_learner(), make_task(other_path, "", 200),
                       make_task(other_path, "", 200));
  ASSERT_EQ(other.train_env->info().name, "inverted_pendulum");
  try {
    other->load_checkpoint(file);
    ADD_FAILURE() << "loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), "another spec of task inverted_pendulum")) << e.what();
    EXPECT_TRUE(has(e.what(), other.train_env->info().spec_hash)) << e.what();
  }
  EXPECT_EQ(other->step(), 0);
}

}  // namespace
}  // namespace opac
