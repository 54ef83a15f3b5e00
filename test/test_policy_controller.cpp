// A checkpoint's policy as a robot's controller (opac/deployment/policy_controller.hpp)
// and the controller's watchdog (opac/util/state_watchdog.hpp).
//
//   PolicyController  from a JointState in any joint order it builds the
//                     observation the simulation gives for the same state,
//                     and commands in actuator units within the control
//                     ranges; a missing joint or a NaN is an error that
//                     changes nothing; tasks with terms a robot cannot give
//                     (contact forces, a floating base's velocity) are
//                     refused naming the terms and their lines; a checkpoint
//                     without its spec (older ones) takes its task's shipped
//                     spec
//                     spec; a spec's history terms are kept from the states
//                     and commands as the simulation kept them; in position
//                     mode the safe command holds the last measured
//                     positions, and is withheld before any
//   StateWatchdog     stale after the given number of periods, bad on a NaN
//                     state, and fresh states resume it
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core_test_support.hpp"
#include "opac/io/checkpoint_file.hpp"
#include "opac/learner/learner.hpp"
#include "opac/deployment/policy_controller.hpp"
#include "opac/training/run_state.hpp"
#include "opac/sim/task_registry.hpp"
#include "opac/util/state_watchdog.hpp"
#include "trainer_rig.hpp"

namespace opac {
namespace {

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A checkpoint of a short InvertedPendulum run.
std::string trained_checkpoint(const opac_test::TempDir& dir) {
  opac::TrainerConfig config = opac_test::small_config();
  config.total_steps = 300;
  opac_test::Rig rig(config, opac_test::small_learner());
  rig->train(0);
  const std::string path = dir.path() + "/ip.ckpt";
  rig->save_checkpoint(path, false);
  return path;
}

// The sim's joint state of a task: hinge and slide joints by name.
RobotState joint_state_of(const MujocoTask& task) {
  RobotState s;
  const mjModel* m = task.model();
  for (int j = 0; j < m->njnt; ++j) {
    s.names.push_back(mj_id2name(m, mjOBJ_JOINT, j));
    s.position.push_back(task.data()->qpos[m->jnt_qposadr[j]]);
    s.velocity.push_back(task.data()->qvel[m->jnt_dofadr[j]]);
  }
  return s;
}

TEST(PolicyController, ObservationOfAJointStateIsTheSimulationsInAnyJointOrder) {
  opac_test::TempDir dir;
  CheckpointPolicy cp = read_checkpoint_policy(trained_checkpoint(dir));
  EXPECT_EQ(cp.task, "inverted_pendulum");
  EXPECT_EQ(cp.spec.name, "inverted_pendulum");
  PolicyController controller(make_task(task_directory() + "/inverted_pendulum.yaml"), std::move(cp.policy));
  EXPECT_EQ(controller.needed_joints(), (std::vector<std::string>{"slider", "hinge"}));
  EXPECT_FALSE(controller.needs_base_pose());

  auto sim = make_task("inverted_pendulum");
  sim->reset(4);
  for (int k = 0; k < 3; ++k) sim->step({0.05});
  RobotState state = joint_state_of(*sim);
  const std::vector<double> command = controller.command(state);
  EXPECT_EQ(controller.observation(), sim->observation());
  ASSERT_EQ(command.size(), 1u);
  EXPECT_GE(command[0], controller.info().ctrl_low[0]);
  EXPECT_LE(command[0], controller.info().ctrl_high[0]);

  // The same state with the joints in the other order, and an extra joint.
  RobotState reversed;
  reversed.names = {"gripper", state.names[1], state.names[0]};
  reversed.position = {0.7, state.position[1], state.position[0]};
  reversed.velocity = {0.0, state.velocity[1], state.velocity[0]};
  controller.reset_previous_action();
  EXPECT_EQ(controller.command(reversed), command);
  EXPECT_EQ(controller.observation(), sim->observation());
  // And back to the first order: the joints are looked up again.
  controller.reset_previous_action();
  EXPECT_EQ(controller.command(state), command);
  EXPECT_EQ(controller.observation(), sim->observation());
}

// The example arm with position servos and a history of its positions and
// actions (no randomisation: a robot's controller is nominal).
std::unique_ptr<MujocoTask> servo_arm() {
  const std::string urdf = std::string(OPAC_TEST_DATA_DIR) + "/../../examples/reacher_arm/two_link_arm.urdf";
  const std::string text =
      "name: servo_arm\nmodel: " + urdf +
      "\nurdf:\n  base: fixed\n  actuators:\n"
      "    - {joint: shoulder, type: position, kp: 2, kv: 0.1}\n"
      "    - {joint: elbow, type: position, kp: 1, kv: 0.05, ctrl_range: [-1, 1]}\n"
      "control_period: 0.02\nepisode_limit: 200\n"
      "reset_noise:\n  - {joints: all, position: {uniform: 0.3}, velocity: {uniform: 0.1}}\n"
      "targets:\n  - {name: goal, low: [-0.4, -0.4, 0.05], high: [0.4, 0.4, 0.05]}\n"
      "observation:\n  - {term: joint_positions, joints: all}\n  - {term: joint_velocities, joints: all}\n"
      "  - {term: target_position, target: goal, frame: base}\n"
      "  - {term: history, of: [joint_positions, action], length: 3}\n"
      "reward:\n  - {term: distance, from: {body: tool}, to: {target: goal}, weight: -1}\n";
  return std::make_unique<MujocoTask>(task_spec_from_text(text, ""));
}

std::unique_ptr<Policy> untrained_policy(const MujocoTask& task, uint64_t seed) {
  LearnerConfig c = LearnerConfig::preset_config("sac", task.info().obs_dim, task.info().act_dim);
  c.hidden = {16, 16};
  c.seed = seed;
  Learner learner(c);
  return std::make_unique<Policy>(learner.policy_snapshot());
}

TEST(PolicyController, HistoryTermsAreKeptAsTheSimulationKeptThem) {
  auto sim = servo_arm();
  PolicyController controller(servo_arm(), untrained_policy(*sim, 3));
  Policy policy = *untrained_policy(*sim, 3);
  for (uint64_t episode : {5, 6}) {
    sim->reset(episode);
    controller.reset_previous_action();  // a new episode, as after the watchdog
    for (int step = 0; step < 12; ++step) {
      RobotState state = joint_state_of(*sim);
      state.targets = sim->targets();
      controller.command(state);
      ASSERT_EQ(controller.observation(), sim->observation()) << "episode " << episode << ", step " << step;
      std::vector<double> action;
      policy.act(sim->observation(), action);
      sim->step(action);
    }
  }
}

TEST(PolicyController, InPositionModeTheSafeCommandHoldsTheLastMeasuredPositions) {
  auto task = servo_arm();
  PolicyController controller(servo_arm(), untrained_policy(*task, 1));
  EXPECT_TRUE(controller.has_position_actuators());
  std::vector<double> safe;
  // Nothing is known yet: nothing may be sent (a zero target would snap the joints).
  EXPECT_FALSE(controller.safe_command({0, 0}, safe));
  controller.remember_positions({"gripper", "shoulder"}, {0.5, 0.7});
  EXPECT_FALSE(controller.safe_command({0, 0}, safe));  // the elbow is still unknown
  controller.remember_positions({"elbow", "shoulder"}, {0.3, -0.2});
  ASSERT_TRUE(controller.safe_command({0, 0}, safe));
  EXPECT_EQ(safe, (std::vector<double>{-0.2, 0.3}));
  // A NaN leaves the last good position; one outside the range is clamped to it.
  controller.remember_positions({"elbow", "shoulder"}, {std::numeric_limits<double>::quiet_NaN(), 0.4});
  ASSERT_TRUE(controller.safe_command({0, 0}, safe));
  EXPECT_EQ(safe, (std::vector<double>{0.4, 0.3}));
  controller.remember_positions({"elbow"}, {1.7});
  ASSERT_TRUE(controller.safe_command({0, 0}, safe));
  EXPECT_EQ(safe, (std::vector<double>{0.4, 1.0}));
  // A policy command remembers the state's positions too.
  RobotState state;
  state.names = {"shoulder", "elbow"};
  state.position = {-0.1, 0.25};
  state.velocity = {0, 0};
  state.targets = {{0.2, 0.1, 0.05}};
  controller.command(state);
  ASSERT_TRUE(controller.safe_command({0, 0}, safe));
  EXPECT_EQ(safe, (std::vector<double>{-0.1, 0.25}));
  EXPECT_THROW(controller.safe_command({0}, safe), std::invalid_argument);

  // Motors: the given safe command, at once.
  opac_test::TempDir dir;
  CheckpointPolicy cp = read_checkpoint_policy(trained_checkpoint(dir));
  PolicyController motors(make_task("inverted_pendulum"), std::move(cp.policy));
  EXPECT_FALSE(motors.has_position_actuators());
  ASSERT_TRUE(motors.safe_command({0.5}, safe));
  EXPECT_EQ(safe, (std::vector<double>{0.5}));
}

TEST(PolicyController, MissingJointsAndNonFiniteValuesAreErrorsThatChangeNothing) {
  opac_test::TempDir dir;
  CheckpointPolicy cp = read_checkpoint_policy(trained_checkpoint(dir));
  PolicyController controller(make_task("inverted_pendulum"), std::move(cp.policy));
  RobotState good;
  good.names = {"slider", "hinge"};
  good.position = {0.01, -0.02};
  good.velocity = {0.0, 0.1};
  const std::vector<double> first = controller.command(good);
  const std::vector<double> obs = controller.observation();

  RobotState missing = good;
  missing.names = {"slider", "hinj"};
  try {
    controller.command(missing);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(has(e.what(), "lacks joint(s) hinge")) << e.what();
  }
  RobotState nan = good;
  nan.position[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(controller.command(nan), std::invalid_argument);
  RobotState short_state = good;
  short_state.velocity = {0.0};
  EXPECT_THROW(controller.command(short_state), std::invalid_argument);
  EXPECT_EQ(controller.observation(), obs);
  // Nothing changed: the same state gives the same command.
  controller.reset_previous_action();
  EXPECT_EQ(controller.command(good), first);
}

TEST(PolicyController, TasksARobotCannotObserveAreRefusedNamingTheTerms) {
  opac_test::TempDir dir;
  for (const char* task : {"ant", "humanoid"}) {
    SCOPED_TRACE(task);
    auto t = make_task(task);
    const auto unavailable = t->terms_a_robot_cannot_give();
    ASSERT_FALSE(unavailable.empty());
    LearnerConfig c = LearnerConfig::preset_config("sac", t->info().obs_dim, t->info().act_dim);
    c.hidden = {8};
    Learner learner(c);
    try {
      PolicyController controller(std::move(t), std::make_unique<Policy>(learner.policy_snapshot()));
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_TRUE(has(e.what(), "contact_forces")) << e.what();
      EXPECT_TRUE(has(e.what(), std::string(task) + ".yaml:")) << e.what();
      EXPECT_TRUE(has(e.what(), "floating base")) << e.what();
    }
  }
}

// A td7 run's checkpoint deploys with its encoder: the controller's policy
// reads SALE's embedding and acts as the trained learner does.
TEST(PolicyController, ASaleCheckpointActsAsItsLearner) {
  opac_test::TempDir dir;
  opac::TrainerConfig config = opac_test::small_config();
  config.total_steps = 300;
  opac::LearnerConfig learner = opac_test::small_learner("inverted_pendulum", "td7");
  learner.sale_zs_dim = 16;
  learner.sale_hidden = 32;
  opac_test::Rig rig(config, learner);
  rig->train(0);
  const std::string path = dir.path() + "/td7.ckpt";
  rig->save_checkpoint(path, false);
  CheckpointPolicy cp = read_checkpoint_policy(path);
  ASSERT_TRUE(cp.policy->sale());
  Policy trained = rig->learner().policy_snapshot();
  PolicyController controller(make_task(task_directory() + "/inverted_pendulum.yaml"), std::move(cp.policy));
  auto sim = make_task("inverted_pendulum");
  sim->reset(5);
  for (int k = 0; k < 3; ++k) sim->step({0.05});
  const std::vector<double> command = controller.command(joint_state_of(*sim));
  std::vector<double> action;
  trained.act(sim->observation(), action);
  ASSERT_EQ(command.size(), 1u);
  // The command is the action mapped onto the control range.
  const double low = controller.info().ctrl_low[0], high = controller.info().ctrl_high[0];
  EXPECT_NEAR(command[0], low + (action[0] + 1.0) * 0.5 * (high - low), 1e-9);
}

TEST(PolicyController, ACheckpointWithoutItsSpecTakesItsTasksShippedSpec) {
  opac_test::TempDir dir;
  const std::string path = trained_checkpoint(dir);
  // The same checkpoint as written before checkpoints carried their spec.
  RunStateSummary s = summarize_run_state(read_checkpoint_file(path));
  s.state.spec_hash.clear();
  s.state.spec_text.clear();
  s.state.spec_file.clear();
  const std::string old_path = dir.path() + "/old.ckpt";
  write_checkpoint_file(old_path, encode_run_state(s.state));
  EXPECT_EQ(read_checkpoint_policy(old_path).spec.hash, make_task("inverted_pendulum")->info().spec_hash);
  // ... and one of a task that has no shipped spec is refused.
  s.state.task = "my_robot";
  write_checkpoint_file(old_path, encode_run_state(s.state));
  try {
    read_checkpoint_policy(old_path);
    ADD_FAILURE() << "read";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), "carries no task spec") && has(e.what(), "my_robot")) << e.what();
  }
  EXPECT_THROW(read_checkpoint_policy(dir.path() + "/none.ckpt"), std::runtime_error);
}

TEST(StateWatchdog, StaleAfterTheGivenPeriodsBadOnNanAndResumes) {
  StateWatchdog w(0.01, 3);
  EXPECT_EQ(w.check(0.0), WatchdogState::kWaiting);
  w.on_state(1.0, true);
  EXPECT_EQ(w.check(1.0), WatchdogState::kOk);
  EXPECT_EQ(w.check(1.0299), WatchdogState::kOk);
  EXPECT_EQ(w.check(1.0301), WatchdogState::kStale);
  EXPECT_TRUE(has(w.describe(1.05), "5.0 periods")) << w.describe(1.05);
  w.on_state(1.06, false, "joint hinge position is not finite");
  EXPECT_EQ(w.check(1.06), WatchdogState::kBadState);
  EXPECT_TRUE(has(w.describe(1.06), "not finite"));
  w.on_state(1.07, true);
  EXPECT_EQ(w.check(1.07), WatchdogState::kOk);
  EXPECT_THROW(StateWatchdog(0.0, 3), std::invalid_argument);
  EXPECT_THROW(StateWatchdog(0.01, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace opac
