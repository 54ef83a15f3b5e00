// rostest of the mujoco_sim node (test/sim_node.test starts the nodes), plus
// pure unit tests of the scene conversions (opac/ros/scene_messages.hpp).
//
// sim_node.test starts, in the test node's namespace:
//   sim/  walker2d, lockstep, episode_limit 20, publish_clock, tf and markers;
//   rt/   walker2d, realtime x4, episode_limit 20, auto_reset, no clock/tf.
// Every node test starts with its own reset, and waits on conditions (with a
// timeout), never on fixed sleeps.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <opac/GetTaskInfo.h>
#include <opac/Observation.h>
#include <opac/Reset.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/LinearMath/Vector3.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <unistd.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "opac/ros/scene_messages.hpp"
#include "opac/sim/task_registry.hpp"

#include "ros_test_support.hpp"

namespace {

using opac_test::wait_for;

constexpr double kTimeout = 15.0;  // seconds of wall time for any one condition
constexpr uint32_t kEpisodeLimit = 20;  // as sim_node.test sets it

// ===========================================================================
// A client of one sim node: records every message it publishes.
// ===========================================================================
class SimClient {
 public:
  explicit SimClient(const std::string& ns) : nh_(ns) {
    obs_sub_ = nh_.subscribe<opac::Observation>("observation", 1000,
                                                [this](const opac::Observation::ConstPtr& m) { obs.push_back(*m); });
    joint_sub_ = nh_.subscribe<sensor_msgs::JointState>(
        "joint_states", 1000, [this](const sensor_msgs::JointState::ConstPtr& m) { joints.push_back(*m); });
    marker_sub_ = nh_.subscribe<visualization_msgs::MarkerArray>(
        "markers", 10, [this](const visualization_msgs::MarkerArray::ConstPtr& m) { markers.push_back(*m); });
    command_pub_ = nh_.advertise<std_msgs::Float64MultiArray>("command", 1000);
    reset_client_ = nh_.serviceClient<opac::Reset>("reset");
    info_client_ = nh_.serviceClient<opac::GetTaskInfo>("get_task_info");
  }

  // Waits until the node's services and the command connection are up.
  bool connect() {
    if (!reset_client_.waitForExistence(ros::Duration(kTimeout))) return false;
    if (!info_client_.waitForExistence(ros::Duration(kTimeout))) return false;
    return wait_for([this] {
      return command_pub_.getNumSubscribers() > 0 && obs_sub_.getNumPublishers() > 0 &&
             joint_sub_.getNumPublishers() > 0;
    }, kTimeout);
  }

  opac::GetTaskInfo::Response info() {
    opac::GetTaskInfo srv;
    EXPECT_TRUE(info_client_.call(srv));
    EXPECT_TRUE(srv.response.success);
    return srv.response;
  }

  // Calls reset and waits for the published first observation; the next
  // observation to read is the one after it.
  opac::Observation reset(uint64_t seed) {
    opac::Reset srv;
    srv.request.seed = seed;
    EXPECT_TRUE(reset_client_.call(srv));
    EXPECT_TRUE(srv.response.success) << srv.response.message;
    const uint32_t episode = srv.response.observation.episode;
    EXPECT_TRUE(wait_for([&] {
      for (size_t i = cursor_; i < obs.size(); ++i) {
        if (obs[i].episode == episode && obs[i].step == 0) return true;
      }
      return false;
    }, kTimeout)) << "the first observation of episode " << episode << " was not published";
    while (cursor_ < obs.size() && !(obs[cursor_].episode == episode && obs[cursor_].step == 0)) ++cursor_;
    if (cursor_ < obs.size()) ++cursor_;
    return srv.response.observation;
  }

  void send(const std::vector<double>& action) {
    std_msgs::Float64MultiArray msg;
    msg.data = action;
    command_pub_.publish(msg);
  }

  // The next observation published (after the ones already read).
  bool next(opac::Observation& out) {
    if (!wait_for([this] { return obs.size() > cursor_; }, kTimeout)) return false;
    out = obs[cursor_++];
    return true;
  }

  // Sends one command and waits for the observation answering it.
  opac::Observation step(const std::vector<double>& action) {
    send(action);
    opac::Observation o;
    EXPECT_TRUE(next(o)) << "no observation answered a command";
    return o;
  }

  // Skips everything received so far.
  void drain() {
    ros::getGlobalCallbackQueue()->callAvailable();
    cursor_ = obs.size();
  }

  std::vector<opac::Observation> obs;
  std::vector<sensor_msgs::JointState> joints;
  std::vector<visualization_msgs::MarkerArray> markers;

 private:
  ros::NodeHandle nh_;
  ros::Subscriber obs_sub_, joint_sub_, marker_sub_;
  ros::Publisher command_pub_;
  ros::ServiceClient reset_client_, info_client_;
  size_t cursor_ = 0;
};

// Shared by the node tests, made in main after ros::init.
std::unique_ptr<SimClient> g_sim;
std::unique_ptr<SimClient> g_rt;
std::unique_ptr<tf2_ros::Buffer> g_tf_buffer;
std::unique_ptr<tf2_ros::TransformListener> g_tf_listener;
std::vector<double> g_clock;  // every /clock value received, in order
ros::Subscriber g_clock_sub;
void on_clock(const rosgraph_msgs::Clock::ConstPtr& c) { g_clock.push_back(c->clock.toSec()); }

// The shipped walker2d model, as the sim loads it.
const mjModel* walker_model() {
  static std::unique_ptr<opac::MujocoTask> task = opac::make_task("walker2d");
  return task->model();
}

std::vector<double> zeros() { return std::vector<double>(walker_model()->nu, 0.0); }

class SimNode : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(g_sim->connect()) << "the lockstep sim (sim/) did not come up";
    g_sim->drain();
  }
};

// ---------------------------------------------------------------------------

TEST_F(SimNode, TaskInfoDescribesWalker2d) {
  const opac::GetTaskInfo::Response info = g_sim->info();
  EXPECT_EQ(info.task, "walker2d");
  EXPECT_EQ(info.obs_dim, 17u);
  EXPECT_EQ(info.act_dim, 6u);
  EXPECT_EQ(info.ctrl_low.size(), 6u);
  EXPECT_EQ(info.ctrl_high.size(), 6u);
  EXPECT_EQ(info.actuator_names.size(), 6u);
  EXPECT_EQ(info.joint_names.size(), 9u);
  EXPECT_NEAR(info.dt, 0.008, 1e-12);
  EXPECT_EQ(info.episode_limit, kEpisodeLimit);
  EXPECT_EQ(info.mode, "lockstep");
}

TEST_F(SimNode, ResetGivesFirstObservation) {
  const opac::Observation first = g_sim->reset(7);
  EXPECT_EQ(first.observation.size(), 17u);
  EXPECT_EQ(first.step, 0u);
  EXPECT_EQ(first.reward, 0.0);
  EXPECT_FALSE(first.terminal);
  EXPECT_FALSE(first.truncated);
  // The published copy is the service's answer.
  const auto published = std::find_if(g_sim->obs.begin(), g_sim->obs.end(), [&](const opac::Observation& o) {
    return o.episode == first.episode && o.step == 0;
  });
  ASSERT_NE(published, g_sim->obs.end());
  EXPECT_EQ(published->observation, first.observation);
  EXPECT_EQ(published->header.stamp, first.header.stamp);
  // Torso height (qpos[1]) about 1.25; reset noise is seeded.
  EXPECT_NEAR(first.observation[0], 1.25, 0.01);
  const opac::Observation again = g_sim->reset(7);
  EXPECT_EQ(again.episode, first.episode + 1);
  EXPECT_EQ(again.observation, first.observation);
  const opac::Observation other = g_sim->reset(8);
  EXPECT_NE(other.observation, first.observation);
}

TEST_F(SimNode, CommandsGiveObservationsInOrder) {
  const opac::Observation first = g_sim->reset(1);
  const double dt = g_sim->info().dt;
  const int n = 10;
  for (int i = 0; i < n; ++i) g_sim->send(zeros());  // pipelined: none may be lost
  ros::Time last = first.header.stamp;
  for (int i = 1; i <= n; ++i) {
    opac::Observation o;
    ASSERT_TRUE(g_sim->next(o)) << "observation " << i << " of " << n << " missing";
    EXPECT_EQ(o.episode, first.episode);
    EXPECT_EQ(o.step, static_cast<uint32_t>(i));
    EXPECT_EQ(o.observation.size(), 17u);
    EXPECT_EQ(o.rejected_commands, first.rejected_commands);
    // Zero action: healthy bonus 1, no control cost, little forward motion.
    EXPECT_GT(o.reward, 0.0);
    EXPECT_NEAR(o.reward, 1.0, 0.5);
    EXPECT_FALSE(o.terminal);
    EXPECT_FALSE(o.truncated);
    EXPECT_NEAR((o.header.stamp - last).toSec(), dt, 1e-6);
    last = o.header.stamp;
  }
  // One at a time (the lockstep protocol): each command, one reply.
  const opac::Observation o = g_sim->step(zeros());
  EXPECT_EQ(o.step, static_cast<uint32_t>(n + 1));
}

TEST_F(SimNode, JointStatesMatchTaskInfo) {
  const mjModel* m = walker_model();
  const opac::GetTaskInfo::Response info = g_sim->info();
  ASSERT_EQ(info.joint_names.size(), static_cast<size_t>(m->njnt));
  std::vector<std::string> expected;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE) expected.push_back(info.joint_names[j]);
  }
  ASSERT_EQ(expected.size(), 9u);

  const opac::Observation first = g_sim->reset(2);
  // A reset always publishes joint states, stamped like the observation.
  const auto at_reset = [&]() -> const sensor_msgs::JointState* {
    for (const auto& js : g_sim->joints) {
      if (js.header.stamp == first.header.stamp) return &js;
    }
    return nullptr;
  };
  ASSERT_TRUE(wait_for([&] { return at_reset() != nullptr; }, kTimeout)) << "no joint_states at the reset";
  const sensor_msgs::JointState js = *at_reset();
  EXPECT_EQ(js.name, expected);
  ASSERT_EQ(js.position.size(), expected.size());
  ASSERT_EQ(js.velocity.size(), expected.size());
  ASSERT_EQ(js.effort.size(), expected.size());
  // walker2d observation = qpos[1:] (8) + clip(qvel, -10, 10) (9).
  for (int i = 1; i < 9; ++i) EXPECT_EQ(js.position[i], first.observation[i - 1]) << js.name[i];
  for (int i = 0; i < 9; ++i) EXPECT_EQ(js.velocity[i], first.observation[8 + i]) << js.name[i];

  // Efforts are the actuator forces: gear 100 times the control on the six
  // actuated hinges, none on the root. At visual_rate 50 Hz and dt 0.008 s,
  // joint states follow steps 3, 6 and 9 (at most every 0.02 s).
  const std::vector<double> half(m->nu, 0.5);
  for (int i = 0; i < 10; ++i) g_sim->step(half);
  ASSERT_TRUE(wait_for([&] { return g_sim->joints.back().header.stamp > first.header.stamp; }, kTimeout))
      << "no joint_states within 10 steps";
  std::vector<const sensor_msgs::JointState*> episode;
  for (const auto& j : g_sim->joints) {
    if (j.header.stamp >= first.header.stamp) episode.push_back(&j);
  }
  ASSERT_GE(episode.size(), 2u);
  const sensor_msgs::JointState& moving = *episode[1];
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(moving.effort[i], 0.0, 1e-9) << moving.name[i];
  for (int i = 3; i < 9; ++i) EXPECT_NEAR(moving.effort[i], 50.0, 1e-9) << moving.name[i];
  for (size_t i = 1; i < episode.size(); ++i) {
    EXPECT_GE((episode[i]->header.stamp - episode[i - 1]->header.stamp).toSec(), 0.02 - 1e-6)
        << "joint_states more often than visual_rate";
  }
}

TEST_F(SimNode, TfHasAFrameForEveryBody) {
  const mjModel* m = walker_model();
  // The listener's /tf connection must be up before the reset publishes: a
  // subscription of this process to /tf shares it, so wait on that.
  ros::Subscriber tf_probe = ros::NodeHandle().subscribe<tf2_msgs::TFMessage>(
      "/tf", 1, boost::function<void(const tf2_msgs::TFMessage::ConstPtr&)>([](const tf2_msgs::TFMessage::ConstPtr&) {}));
  ASSERT_TRUE(wait_for([&] { return tf_probe.getNumPublishers() > 0; }, kTimeout)) << "nobody publishes /tf";
  const opac::Observation first = g_sim->reset(3);
  const ros::Time stamp = first.header.stamp;  // a reset always publishes tf
  for (int b = 1; b < m->nbody; ++b) {
    const std::string frame = mj_id2name(m, mjOBJ_BODY, b);
    EXPECT_TRUE(wait_for([&] { return g_tf_buffer->canTransform("world", frame, stamp); }, kTimeout))
        << "no transform world -> " << frame << " at the reset";
  }
  const geometry_msgs::TransformStamped torso = g_tf_buffer->lookupTransform("world", "torso", stamp);
  EXPECT_EQ(torso.header.stamp, stamp);
  EXPECT_NEAR(torso.transform.translation.z, first.observation[0], 1e-9);  // qpos[1], the torso height
  EXPECT_NEAR(torso.transform.translation.y, 0.0, 1e-9);                   // a planar walker
  const auto& q = torso.transform.rotation;
  EXPECT_NEAR(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, 1e-9);
  // Upright but for the reset noise: w (last in ROS) carries the identity,
  // and the pitch about y is the rooty angle qpos[2] = observation[1].
  EXPECT_NEAR(q.w, 1.0, 1e-3);
  EXPECT_NEAR(2 * std::atan2(q.y, q.w), first.observation[1], 1e-9);
  // Every frame tf knows is a body frame, the world, or the view frame at
  // the spec's base body (the torso).
  std::vector<std::string> frames;
  g_tf_buffer->_getFrameStrings(frames);
  for (const std::string& f : frames) {
    EXPECT_TRUE(f == "world" || f == opac::scene::kViewFrame || mj_name2id(m, mjOBJ_BODY, f.c_str()) > 0)
        << "unexpected frame " << f;
  }
  ASSERT_TRUE(wait_for([&] { return g_tf_buffer->canTransform("torso", opac::scene::kViewFrame, stamp); }, kTimeout));
  const geometry_msgs::TransformStamped view = g_tf_buffer->lookupTransform("world", opac::scene::kViewFrame, stamp);
  EXPECT_NEAR(view.transform.translation.z, torso.transform.translation.z, 1e-9);
}

TEST_F(SimNode, MarkersOnePerGeomFrameLocked) {
  const mjModel* m = walker_model();
  g_sim->reset(4);
  ASSERT_TRUE(wait_for([&] { return !g_sim->markers.empty(); }, kTimeout)) << "no markers";
  const visualization_msgs::MarkerArray& array = g_sim->markers.back();
  std::map<std::string, int> expected_per_frame;
  size_t expected = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const int b = m->geom_bodyid[g];
    const int k = m->geom_type[g] == mjGEOM_CAPSULE ? 3 : 1;
    expected_per_frame[b == 0 ? "world" : mj_id2name(m, mjOBJ_BODY, b)] += k;
    expected += k;
  }
  EXPECT_EQ(expected, 22u);  // the floor and seven capsules (torso, two legs of three)
  ASSERT_EQ(array.markers.size(), expected);
  std::map<std::string, int> per_frame;
  std::set<int> ids;
  for (const visualization_msgs::Marker& mk : array.markers) {
    EXPECT_EQ(mk.ns, "geoms");
    EXPECT_TRUE(mk.frame_locked);
    EXPECT_EQ(mk.action, visualization_msgs::Marker::ADD);
    EXPECT_GT(mk.color.a, 0.0f);
    ids.insert(mk.id);
    ++per_frame[mk.header.frame_id];
  }
  EXPECT_EQ(ids.size(), array.markers.size()) << "marker ids are not unique";
  EXPECT_EQ(per_frame, expected_per_frame);
  // The thigh: a capsule 0.45 m long, radius 0.05, as a cylinder and two spheres.
  int cylinders = 0, spheres = 0;
  for (const visualization_msgs::Marker& mk : array.markers) {
    if (mk.header.frame_id != "thigh") continue;
    if (mk.type == visualization_msgs::Marker::CYLINDER) {
      ++cylinders;
      EXPECT_NEAR(mk.scale.z, 0.45, 1e-9);
      EXPECT_NEAR(mk.scale.x, 0.1, 1e-9);
    } else if (mk.type == visualization_msgs::Marker::SPHERE) {
      ++spheres;
      EXPECT_NEAR(mk.scale.x, 0.1, 1e-9);
    }
  }
  EXPECT_EQ(cylinders, 1);
  EXPECT_EQ(spheres, 2);
}

TEST_F(SimNode, MalformedCommandsAreRefused) {
  const opac::Observation first = g_sim->reset(5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> with_nan = zeros(), with_inf = zeros(), with_minus_inf = zeros();
  with_nan[2] = nan;
  with_inf[0] = inf;
  with_minus_inf[5] = -inf;
  const std::vector<std::vector<double>> bad = {std::vector<double>(5, 0.0), std::vector<double>(7, 0.0),
                                                std::vector<double>(), with_nan, with_inf, with_minus_inf};
  uint32_t rejected = first.rejected_commands;
  for (size_t i = 0; i < bad.size(); ++i) {
    const opac::Observation o = g_sim->step(bad[i]);
    EXPECT_EQ(o.rejected_commands, ++rejected) << "bad command " << i;
    EXPECT_EQ(o.episode, first.episode);
    EXPECT_EQ(o.step, 0u) << "the sim stepped on bad command " << i;
    EXPECT_EQ(o.observation, first.observation);
    EXPECT_EQ(o.header.stamp, first.header.stamp);
    EXPECT_EQ(o.reward, first.reward);
  }
  const opac::Observation good = g_sim->step(zeros());
  EXPECT_EQ(good.step, 1u);
  EXPECT_EQ(good.rejected_commands, rejected);
  EXPECT_GT(good.reward, 0.0);
}

TEST_F(SimNode, CommandsAfterTruncationAreRefusedUntilReset) {
  const opac::Observation first = g_sim->reset(6);
  opac::Observation o;
  for (uint32_t i = 1; i <= kEpisodeLimit; ++i) {
    o = g_sim->step(zeros());
    ASSERT_EQ(o.step, i);
    ASSERT_FALSE(o.terminal) << "walker2d fell within " << kEpisodeLimit << " zero-action steps";
    EXPECT_EQ(o.truncated, i == kEpisodeLimit);
  }
  const opac::Observation last = o;
  for (int k = 1; k <= 2; ++k) {
    const opac::Observation refused = g_sim->step(zeros());
    EXPECT_EQ(refused.rejected_commands, last.rejected_commands + k);
    EXPECT_EQ(refused.step, kEpisodeLimit);
    EXPECT_TRUE(refused.truncated);
    EXPECT_EQ(refused.episode, first.episode);
    EXPECT_EQ(refused.observation, last.observation);
    EXPECT_EQ(refused.header.stamp, last.header.stamp);
  }
  const opac::Observation again = g_sim->reset(6);
  EXPECT_EQ(again.episode, first.episode + 1);
  EXPECT_EQ(again.step, 0u);
  EXPECT_FALSE(again.truncated);
  EXPECT_GT(again.header.stamp, last.header.stamp);
  const opac::Observation works = g_sim->step(zeros());
  EXPECT_EQ(works.step, 1u);
  EXPECT_EQ(works.rejected_commands, last.rejected_commands + 2);
}

TEST_F(SimNode, ClockStrictlyIncreasesAcrossResets) {
  ASSERT_TRUE(wait_for([] { return g_clock_sub.getNumPublishers() > 0; }, kTimeout)) << "nobody publishes /clock";
  const size_t before = g_clock.size();
  opac::Observation o = g_sim->reset(10);
  for (int i = 0; i < 3; ++i) o = g_sim->step(zeros());
  o = g_sim->reset(11);
  for (int i = 0; i < 3; ++i) o = g_sim->step(zeros());
  // One /clock per reset and per step, the last one at the last observation.
  ASSERT_TRUE(wait_for([&] { return g_clock.size() >= before + 8 && g_clock.back() == o.header.stamp.toSec(); }, kTimeout))
      << "got " << g_clock.size() - before << " /clock messages";
  for (size_t i = 1; i < g_clock.size(); ++i) {
    EXPECT_GT(g_clock[i], g_clock[i - 1]) << "/clock went from " << g_clock[i - 1] << " to " << g_clock[i];
  }
  // Observation stamps too, over every episode so far: a refused command
  // repeats the stamp, anything else moves it forward.
  const auto& all = g_sim->obs;
  for (size_t i = 1; i < all.size(); ++i) {
    if (all[i].rejected_commands != all[i - 1].rejected_commands) {
      EXPECT_EQ(all[i].header.stamp, all[i - 1].header.stamp);
    } else {
      EXPECT_GT(all[i].header.stamp, all[i - 1].header.stamp) << "observation " << i;
    }
  }
}

// ---------------------------------------------------------------------------
// The realtime sim (rt/): time passes without commands; episodes restart.

TEST(SimNodeRealtime, AdvancesWithoutCommandsAndAutoResets) {
  ASSERT_TRUE(g_rt->connect()) << "the realtime sim (rt/) did not come up";
  EXPECT_EQ(g_rt->info().mode, "realtime");
  g_rt->drain();
  const size_t start = g_rt->obs.size();
  // Episodes of 20 steps at 4x realtime last 40 ms: within the timeout we see
  // steps advance, an episode end, and the next episode's step 0.
  bool ended = false, restarted = false;
  uint32_t ended_episode = 0;
  ASSERT_TRUE(wait_for([&] {
    for (size_t i = start; i < g_rt->obs.size(); ++i) {
      const opac::Observation& o = g_rt->obs[i];
      if (!ended && (o.truncated || o.terminal)) {
        ended = true;
        ended_episode = o.episode;
      } else if (ended && o.episode == ended_episode + 1 && o.step == 0) {
        restarted = true;
      }
    }
    return restarted;
  }, kTimeout)) << "no auto-reset seen";
  for (size_t i = start + 1; i < g_rt->obs.size(); ++i) {
    EXPECT_GT(g_rt->obs[i].header.stamp, g_rt->obs[i - 1].header.stamp);
  }
  // A bad command is refused and counted; the sim keeps running.
  const uint32_t rejected = g_rt->obs.back().rejected_commands;
  g_rt->send(std::vector<double>(3, 0.0));
  EXPECT_TRUE(wait_for([&] { return g_rt->obs.back().rejected_commands == rejected + 1; }, kTimeout));
  const uint32_t step = g_rt->obs.back().step, episode = g_rt->obs.back().episode;
  EXPECT_TRUE(wait_for([&] { return g_rt->obs.back().step != step || g_rt->obs.back().episode != episode; }, kTimeout));
}

// ===========================================================================
// Pure unit tests of the scene conversions, on hand-built models.
// ===========================================================================

// Loads an MJCF string (via a temporary file, MuJoCo 2.2 loads files).
std::unique_ptr<mjModel, opac::MjModelDeleter> load_xml(const std::string& xml) {
  char path[] = "/tmp/opac_scene_testXXXXXX.xml";
  const int fd = mkstemps(path, 4);
  EXPECT_GE(fd, 0);
  FILE* f = fdopen(fd, "w");
  std::fputs(xml.c_str(), f);
  std::fclose(f);
  char error[1000] = "";
  mjModel* m = mj_loadXML(path, nullptr, error, sizeof(error));
  std::remove(path);
  EXPECT_NE(m, nullptr) << error;
  return std::unique_ptr<mjModel, opac::MjModelDeleter>(m);
}

// A body rotated 60 degrees about (0, 0.6, 0.8): MuJoCo quaternion
// (w, x, y, z) = (cos 30, 0, 0.6 sin 30, 0.8 sin 30) = (0.866, 0, 0.3, 0.4).
const char* kSceneXml = R"(
<mujoco>
  <asset><material name="red" rgba="1 0 0 1"/></asset>
  <worldbody>
    <geom name="ground" type="plane" size="2 3 0.1" pos="0 0 0.5" rgba="0.1 0.2 0.3 1"/>
    <body name="b" pos="1 2 3" axisangle="0 0.6 0.8 60">
      <geom name="cap" type="capsule" fromto="0 0 0  0 0 -0.4" size="0.05" material="red"/>
      <geom name="ball" type="sphere" size="0.1" pos="0.3 0 0"/>
      <geom name="brick" type="box" size="0.1 0.2 0.3"/>
      <geom name="can" type="cylinder" size="0.07 0.15"/>
      <geom name="egg" type="ellipsoid" size="0.1 0.2 0.3"/>
      <body>
        <geom type="sphere" size="0.01"/>
      </body>
    </body>
  </worldbody>
</mujoco>)";

TEST(SceneMessages, QuaternionOrderMujocoToRos) {
  const mjtNum wxyz[4] = {0.8660254037844386, 0.0, 0.3, 0.4};
  const geometry_msgs::Quaternion q = opac::scene::quaternion_from_mujoco(wxyz);
  EXPECT_EQ(q.x, 0.0);
  EXPECT_EQ(q.y, 0.3);
  EXPECT_EQ(q.z, 0.4);
  EXPECT_EQ(q.w, 0.8660254037844386);
  mjtNum back[4];
  opac::scene::quaternion_to_mujoco(q, back);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(back[i], wxyz[i]);
}

TEST(SceneMessages, BodyTransformsFromXposXquat) {
  auto m = load_xml(kSceneXml);
  ASSERT_TRUE(m);
  mjData* d = mj_makeData(m.get());
  mj_forward(m.get(), d);
  const tf2_msgs::TFMessage tf = opac::scene::make_body_transforms(m.get(), d, ros::Time(2.5), "p/", "map");
  ASSERT_EQ(tf.transforms.size(), 2u);  // every body but the world
  const geometry_msgs::TransformStamped& t = tf.transforms[0];
  EXPECT_EQ(t.header.frame_id, "map");
  EXPECT_EQ(t.child_frame_id, "p/b");
  EXPECT_EQ(tf.transforms[1].child_frame_id, "p/body2");  // unnamed body
  EXPECT_EQ(t.header.stamp, ros::Time(2.5));
  // With a view body: one more frame, p/opac_view, at that body (identity).
  const tf2_msgs::TFMessage viewed = opac::scene::make_body_transforms(m.get(), d, ros::Time(3.0), "p/", "map", 2);
  ASSERT_EQ(viewed.transforms.size(), 3u);
  const geometry_msgs::TransformStamped& v = viewed.transforms[2];
  EXPECT_EQ(v.header.frame_id, "p/body2");
  EXPECT_EQ(v.child_frame_id, std::string("p/") + opac::scene::kViewFrame);
  EXPECT_EQ(v.header.stamp, ros::Time(3.0));
  EXPECT_EQ(v.transform.translation.x, 0.0);
  EXPECT_EQ(v.transform.rotation.w, 1.0);
  EXPECT_NEAR(t.transform.translation.x, 1.0, 1e-12);
  EXPECT_NEAR(t.transform.translation.y, 2.0, 1e-12);
  EXPECT_NEAR(t.transform.translation.z, 3.0, 1e-12);
  EXPECT_NEAR(t.transform.rotation.x, 0.0, 1e-9);
  EXPECT_NEAR(t.transform.rotation.y, 0.3, 1e-9);
  EXPECT_NEAR(t.transform.rotation.z, 0.4, 1e-9);
  EXPECT_NEAR(t.transform.rotation.w, std::sqrt(0.75), 1e-9);
  // The ROS rotation turns vectors as MuJoCo's rotation matrix xmat does.
  const auto& r = t.transform.rotation;
  const tf2::Quaternion q(r.x, r.y, r.z, r.w);
  for (int axis = 0; axis < 3; ++axis) {
    tf2::Vector3 v(axis == 0, axis == 1, axis == 2);
    const tf2::Vector3 rotated = tf2::quatRotate(q, v);
    const mjtNum* xmat = d->xmat + 9 * 1;  // row-major; column `axis` is the image of that axis
    EXPECT_NEAR(rotated.x(), xmat[0 + axis], 1e-9);
    EXPECT_NEAR(rotated.y(), xmat[3 + axis], 1e-9);
    EXPECT_NEAR(rotated.z(), xmat[6 + axis], 1e-9);
  }
  mj_deleteData(d);
}

TEST(SceneMessages, CapsuleIsACylinderAndTwoSpheres) {
  auto m = load_xml(kSceneXml);
  ASSERT_TRUE(m);
  const int cap = mj_name2id(m.get(), mjOBJ_GEOM, "cap");
  const auto markers = opac::scene::geom_markers(m.get(), cap, "p/", "map");
  ASSERT_EQ(markers.size(), 3u);
  EXPECT_EQ(markers[0].type, visualization_msgs::Marker::CYLINDER);
  EXPECT_NEAR(markers[0].scale.x, 0.1, 1e-12);
  EXPECT_NEAR(markers[0].scale.y, 0.1, 1e-12);
  EXPECT_NEAR(markers[0].scale.z, 0.4, 1e-12);  // the length between the end centres
  EXPECT_NEAR(markers[0].pose.position.z, -0.2, 1e-12);
  std::vector<double> end_z;
  for (int i = 1; i < 3; ++i) {
    EXPECT_EQ(markers[i].type, visualization_msgs::Marker::SPHERE);
    EXPECT_NEAR(markers[i].scale.x, 0.1, 1e-12);
    EXPECT_NEAR(markers[i].scale.y, 0.1, 1e-12);
    EXPECT_NEAR(markers[i].scale.z, 0.1, 1e-12);
    EXPECT_NEAR(markers[i].pose.position.x, 0.0, 1e-12);
    EXPECT_NEAR(markers[i].pose.position.y, 0.0, 1e-12);
    end_z.push_back(markers[i].pose.position.z);
  }
  std::sort(end_z.begin(), end_z.end());
  EXPECT_NEAR(end_z[0], -0.4, 1e-12);
  EXPECT_NEAR(end_z[1], 0.0, 1e-12);
  for (const auto& mk : markers) {
    EXPECT_EQ(mk.header.frame_id, "p/b");
    EXPECT_TRUE(mk.frame_locked);
    EXPECT_EQ(mk.ns, "geoms");
    EXPECT_FLOAT_EQ(mk.color.r, 1.0f);  // the material's colour
    EXPECT_FLOAT_EQ(mk.color.g, 0.0f);
  }
}

TEST(SceneMessages, OtherGeomTypes) {
  auto m = load_xml(kSceneXml);
  ASSERT_TRUE(m);
  const auto one = [&](const char* name) {
    const auto v = opac::scene::geom_markers(m.get(), mj_name2id(m.get(), mjOBJ_GEOM, name), "", "map");
    EXPECT_EQ(v.size(), 1u) << name;
    return v.at(0);
  };
  const auto ball = one("ball");
  EXPECT_EQ(ball.type, visualization_msgs::Marker::SPHERE);
  EXPECT_NEAR(ball.scale.x, 0.2, 1e-12);
  EXPECT_NEAR(ball.pose.position.x, 0.3, 1e-12);
  EXPECT_EQ(ball.header.frame_id, "b");
  const auto brick = one("brick");
  EXPECT_EQ(brick.type, visualization_msgs::Marker::CUBE);
  EXPECT_NEAR(brick.scale.x, 0.2, 1e-12);
  EXPECT_NEAR(brick.scale.y, 0.4, 1e-12);
  EXPECT_NEAR(brick.scale.z, 0.6, 1e-12);
  const auto can = one("can");
  EXPECT_EQ(can.type, visualization_msgs::Marker::CYLINDER);
  EXPECT_NEAR(can.scale.x, 0.14, 1e-12);
  EXPECT_NEAR(can.scale.z, 0.3, 1e-12);
  const auto egg = one("egg");
  EXPECT_EQ(egg.type, visualization_msgs::Marker::SPHERE);
  EXPECT_NEAR(egg.scale.y, 0.4, 1e-12);
  EXPECT_NEAR(egg.scale.z, 0.6, 1e-12);
  const auto ground = one("ground");  // a thin box whose top face is the plane
  EXPECT_EQ(ground.type, visualization_msgs::Marker::CUBE);
  EXPECT_EQ(ground.header.frame_id, "map");
  EXPECT_NEAR(ground.scale.x, 4.0, 1e-12);
  EXPECT_NEAR(ground.scale.y, 6.0, 1e-12);
  EXPECT_NEAR(ground.pose.position.z + 0.5 * ground.scale.z, 0.5, 1e-12);
  EXPECT_FLOAT_EQ(ground.color.b, 0.3f);  // its own rgba

  const auto all = opac::scene::make_geom_markers(m.get(), "", "map", ros::Time(1.0));
  EXPECT_EQ(all.markers.size(), 1u + 3u + 4u + 1u);
  for (size_t i = 0; i < all.markers.size(); ++i) {
    EXPECT_EQ(all.markers[i].id, static_cast<int>(i));
    EXPECT_EQ(all.markers[i].header.stamp, ros::Time(1.0));
  }
}

TEST(SceneMessages, JointStateHasHingeAndSlideJointsOnly) {
  auto m = load_xml(R"(
<mujoco>
  <worldbody>
    <body name="root">
      <freejoint name="free"/>
      <geom type="sphere" size="0.1"/>
      <body name="arm" pos="0.2 0 0">
        <joint name="hinge" type="hinge" axis="0 0 1"/>
        <joint name="slide" type="slide" axis="1 0 0"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
        <body name="wrist" pos="0.2 0 0">
          <joint name="ball" type="ball"/>
          <geom type="box" size="0.02 0.02 0.02"/>
          <body name="finger" pos="0.05 0 0">
            <joint name="tip" type="hinge" axis="0 1 0"/>
            <geom type="sphere" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" gear="10"/></actuator>
</mujoco>)");
  ASSERT_TRUE(m);
  mjData* d = mj_makeData(m.get());
  // qpos: free (7), hinge, slide, ball (4), tip; qvel: free (6), hinge, slide, ball (3), tip.
  d->qpos[7] = 0.11;
  d->qpos[8] = 0.22;
  d->qpos[13] = 0.33;
  d->qvel[6] = 1.1;
  d->qvel[7] = 2.2;
  d->qvel[11] = 3.3;
  d->ctrl[0] = 0.3;
  mj_forward(m.get(), d);
  const sensor_msgs::JointState js = opac::scene::make_joint_state(m.get(), d, ros::Time(4.0));
  EXPECT_EQ(js.name, (std::vector<std::string>{"hinge", "slide", "tip"}));
  EXPECT_EQ(js.position, (std::vector<double>{0.11, 0.22, 0.33}));
  EXPECT_EQ(js.velocity, (std::vector<double>{1.1, 2.2, 3.3}));
  ASSERT_EQ(js.effort.size(), 3u);
  EXPECT_NEAR(js.effort[0], 3.0, 1e-12);  // gear 10 x ctrl 0.3
  EXPECT_NEAR(js.effort[1], 0.0, 1e-12);
  EXPECT_NEAR(js.effort[2], 0.0, 1e-12);
  EXPECT_EQ(js.header.stamp, ros::Time(4.0));
  mj_deleteData(d);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_sim_node");
  ros::NodeHandle nh;
  g_sim = std::make_unique<SimClient>("sim");
  g_rt = std::make_unique<SimClient>("rt");
  g_tf_buffer = std::make_unique<tf2_ros::Buffer>();
  g_tf_listener = std::make_unique<tf2_ros::TransformListener>(*g_tf_buffer);
  g_clock_sub = nh.subscribe("/clock", 1000, on_clock);
  const int result = RUN_ALL_TESTS();
  g_clock_sub.shutdown();
  g_tf_listener.reset();
  g_tf_buffer.reset();
  g_rt.reset();
  g_sim.reset();
  return result;
}
