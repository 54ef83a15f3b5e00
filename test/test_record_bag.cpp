// rostest of launch/record.launch (test/record_bag.test starts the nodes):
// a bag recorded from a lockstep walker2d evaluation, read back with the
// rosbag C++ API.
//
// record_bag.test starts, at the top level of the test's graph:
//   play/sim   mujoco_sim, walker2d, lockstep, episode_limit 100, publishing
//              /clock, /tf and markers;
//   record     launch/record.launch (ns play), `rosbag record -O <bag>`;
//   this node, with the private parameters
//     ~bag           the bag record.launch writes (required)
//     ~sim           the sim node's name (/play/sim)
//     ~recorder      the recorder's node name (/record)
//     ~steps         control steps to drive (300)
//     ~step_period   wall seconds between commands (0.004; see below)
//     ~keep_bag      leave the bag in place after the test (false)
//
// The first test drives the evaluation: it waits until the recorder is
// connected to every topic the sim publishes (the sim's own bus info, as
// `rosnode info` shows it), resets the sim, sends zero commands for the first
// episode and uniform random ones after it, resetting at every terminal or
// truncated observation, and keeps every observation it saw. It paces its
// commands (~step_period): a lockstep sim driven flat out can outrun the
// 100-message queues between it and rosbag record, which then drops
// messages (seen here unpaced: 300 of 312 observations), and the tests below
// want every one. Then, after a second for the last messages, it stops the
// recorder through the node's XML-RPC `shutdown` call (what `rosnode kill`
// does; rosbag record closes the bag on it as on SIGINT) and waits for
// <bag> to replace <bag>.active. The other tests read that bag: the topics
// and types, /tf (every body but the world in every message, poses at the
// reset equal to the in-process task's), the markers (every geom: walker2d's
// floor and 7 capsules, 22 markers, equal to what scene::make_geom_markers
// builds from the model), /clock (strictly increasing, and one tick per
// observation), joint_states (every hinge and slide joint) and observation
// (every one this node saw, in order, unchanged).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <opac/GetTaskInfo.h>
#include <opac/Observation.h>
#include <opac/Reset.h>
#include <ros/callback_queue.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/MarkerArray.h>
#include <xmlrpcpp/XmlRpcClient.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "opac/ros/scene_messages.hpp"
#include "opac/sim/task_registry.hpp"

#include "ros_test_support.hpp"

namespace {

using opac_test::wait_for;

constexpr double kTimeout = 30.0;  // seconds of wall time for any one condition
constexpr uint64_t kFirstSeed = 11;
constexpr double kVisualRate = 50.0;  // as record_bag.test sets it

// What the parameters and the driving test leave for the bag tests.
struct Recording {
  std::string bag;
  std::string sim = "/play/sim";
  std::string recorder = "/record";
  std::string ns = "/play";
  int steps = 300;
  double step_period = 0.004;
  bool keep_bag = false;

  bool recorded = false;                  // the bag was closed by the recorder
  std::vector<opac::Observation> seen;    // every observation from the first reset on
  std::vector<uint64_t> reset_seeds;      // the seed of each episode the test started
  int episodes_ended = 0;                 // terminal or truncated observations seen
};
Recording g_rec;

bool file_exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// ---- the node XML-RPC API (as rosnode uses it) -----------------------------

// The XML-RPC URI of a node, from the master; "" when it is not registered.
std::string lookup_node(const std::string& node) {
  XmlRpc::XmlRpcValue request, response, payload;
  request[0] = ros::this_node::getName();
  request[1] = node;
  if (!ros::master::execute("lookupNode", request, response, payload, false)) return "";
  return payload.getType() == XmlRpc::XmlRpcValue::TypeString ? static_cast<std::string>(payload) : "";
}

// Calls `method` on a node's XML-RPC server with [caller_id, extra...].
bool call_node(const std::string& uri, const std::string& method, const std::vector<std::string>& extra,
               XmlRpc::XmlRpcValue& result) {
  std::string host;
  uint32_t port = 0;
  if (!ros::network::splitURI(uri, host, port)) return false;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue params;
  params[0] = ros::this_node::getName();
  for (size_t i = 0; i < extra.size(); ++i) params[static_cast<int>(i + 1)] = extra[i];
  const bool ok = client.execute(method.c_str(), params, result) && !client.isFault();
  client.close();
  return ok && result.getType() == XmlRpc::XmlRpcValue::TypeArray && result.size() >= 3 &&
         static_cast<int>(result[0]) == 1;
}

// The topics on which `publisher_node` has a connected subscriber link to
// `subscriber_node` (its getBusInfo, outbound entries).
std::set<std::string> connected_topics(const std::string& publisher_node, const std::string& subscriber_node) {
  std::set<std::string> topics;
  const std::string uri = lookup_node(publisher_node);
  if (uri.empty()) return topics;
  XmlRpc::XmlRpcValue result;
  if (!call_node(uri, "getBusInfo", {}, result)) return topics;
  XmlRpc::XmlRpcValue& links = result[2];
  if (links.getType() != XmlRpc::XmlRpcValue::TypeArray) return topics;
  for (int i = 0; i < links.size(); ++i) {
    XmlRpc::XmlRpcValue& link = links[i];
    if (link.getType() != XmlRpc::XmlRpcValue::TypeArray || link.size() < 5) continue;
    if (link[1].getType() != XmlRpc::XmlRpcValue::TypeString || link[2].getType() != XmlRpc::XmlRpcValue::TypeString ||
        link[4].getType() != XmlRpc::XmlRpcValue::TypeString)
      continue;
    if (static_cast<std::string>(link[2]) != "o") continue;
    if (static_cast<std::string>(link[1]) != subscriber_node) continue;
    topics.insert(static_cast<std::string>(link[4]));
  }
  return topics;
}

// ---- the model --------------------------------------------------------------

const opac::MujocoTask& walker() {
  static std::unique_ptr<opac::MujocoTask> task = opac::make_task("walker2d");
  return *task;
}

std::vector<std::string> body_frames(const mjModel* m) {
  std::vector<std::string> frames;
  for (int b = 1; b < m->nbody; ++b) frames.push_back(opac::scene::body_frame(m, b, "", "world"));
  return frames;
}

// Markers per geom as the README promises: capsules 3 (a cylinder and two
// spheres), meshes and height fields none, every other geom 1.
int expected_marker_count(const mjModel* m) {
  int n = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const int type = m->geom_type[g];
    n += type == mjGEOM_CAPSULE ? 3 : (type == mjGEOM_MESH || type == mjGEOM_HFIELD) ? 0 : 1;
  }
  return n;
}

// ---- the bag, read once -------------------------------------------------------

struct BagContents {
  bool opened = false;
  std::string error;
  std::map<std::string, std::string> types;  // topic -> datatype
  std::vector<tf2_msgs::TFMessage> tf;        // the recorded sim's (/play/sim)
  std::vector<tf2_msgs::TFMessage> other_tf;  // another sim's on the same /tf (a training sim, train/ frames)
  std::vector<rosgraph_msgs::Clock> clock;
  std::vector<sensor_msgs::JointState> joints;
  std::vector<visualization_msgs::MarkerArray> markers;
  std::vector<opac::Observation> obs;
};

const BagContents& bag_contents() {
  static BagContents c;
  static bool loaded = false;
  if (loaded) return c;
  loaded = true;
  if (!g_rec.recorded) {
    c.error = "no closed bag (the recording test failed)";
    return c;
  }
  try {
    rosbag::Bag bag(g_rec.bag, rosbag::bagmode::Read);
    rosbag::View view(bag);
    for (const rosbag::ConnectionInfo* info : view.getConnections()) c.types[info->topic] = info->datatype;
    for (const rosbag::MessageInstance& m : view) {
      const std::string& topic = m.getTopic();
      if (topic == "/tf") {
        if (auto p = m.instantiate<tf2_msgs::TFMessage>()) {
          (m.getCallerId() == g_rec.sim ? c.tf : c.other_tf).push_back(*p);
        }
      } else if (topic == "/clock") {
        if (auto p = m.instantiate<rosgraph_msgs::Clock>()) c.clock.push_back(*p);
      } else if (topic == g_rec.ns + "/joint_states") {
        if (auto p = m.instantiate<sensor_msgs::JointState>()) c.joints.push_back(*p);
      } else if (topic == g_rec.ns + "/markers") {
        if (auto p = m.instantiate<visualization_msgs::MarkerArray>()) c.markers.push_back(*p);
      } else if (topic == g_rec.ns + "/observation") {
        if (auto p = m.instantiate<opac::Observation>()) c.obs.push_back(*p);
      }
    }
    bag.close();
    c.opened = true;
  } catch (const std::exception& e) {
    c.error = std::string("cannot read ") + g_rec.bag + ": " + e.what();
  }
  return c;
}

#define REQUIRE_BAG(c)                          \
  const BagContents& c = bag_contents();        \
  ASSERT_TRUE(c.opened) << c.error

// Index of the first bag observation equal (episode, step) to the test's
// first one, or -1.
long first_seen_in_bag(const BagContents& c) {
  if (g_rec.seen.empty()) return -1;
  for (size_t i = 0; i < c.obs.size(); ++i) {
    if (c.obs[i].episode == g_rec.seen[0].episode && c.obs[i].step == g_rec.seen[0].step) return static_cast<long>(i);
  }
  return -1;
}

// ===========================================================================
// 1. Drive a lockstep evaluation while record.launch records, then close it.
// ===========================================================================
TEST(RecordBag, RecordsALockstepEvaluationAndClosesTheBag) {
  ASSERT_FALSE(g_rec.bag.empty()) << "~bag is not set";
  const std::string active = g_rec.bag + ".active";

  ros::NodeHandle nh(g_rec.ns);
  std::vector<opac::Observation> received;
  ros::Subscriber obs_sub = nh.subscribe<opac::Observation>(
      "observation", 1000, [&](const opac::Observation::ConstPtr& m) { received.push_back(*m); });
  ros::Publisher command_pub = nh.advertise<std_msgs::Float64MultiArray>("command", 100);
  ros::ServiceClient reset_client = nh.serviceClient<opac::Reset>("reset");
  ros::ServiceClient info_client = nh.serviceClient<opac::GetTaskInfo>("get_task_info");
  ASSERT_TRUE(reset_client.waitForExistence(ros::Duration(kTimeout))) << "no " << g_rec.ns << "/reset";
  ASSERT_TRUE(info_client.waitForExistence(ros::Duration(kTimeout)));
  opac::GetTaskInfo info;
  ASSERT_TRUE(info_client.call(info));
  ASSERT_EQ(info.response.task, "walker2d");
  ASSERT_EQ(info.response.mode, "lockstep");
  const size_t act_dim = info.response.act_dim;
  ASSERT_EQ(act_dim, 6u);
  ASSERT_TRUE(wait_for([&] { return command_pub.getNumSubscribers() > 0 && obs_sub.getNumPublishers() > 0; }, kTimeout))
      << "no connection to the sim";

  // The recorder must hold a live connection to every topic before the run
  // starts, or the first messages would be lost.
  const std::set<std::string> wanted = {"/tf", "/clock", g_rec.ns + "/joint_states", g_rec.ns + "/markers",
                                        g_rec.ns + "/observation"};
  std::set<std::string> have;
  const bool connected = wait_for([&] {
    have = connected_topics(g_rec.sim, g_rec.recorder);
    for (const std::string& t : wanted) {
      if (!have.count(t)) return false;
    }
    return true;
  }, kTimeout);
  std::string have_text;
  for (const std::string& t : have) have_text += " " + t;
  ASSERT_TRUE(connected) << g_rec.recorder << " is not connected to every topic of " << g_rec.sim
                         << "; connected:" << have_text;
  ASSERT_TRUE(wait_for([&] { return file_exists(active); }, kTimeout)) << active << " does not exist while recording";

  // Drive: zeros in the first episode, uniform random commands after it.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  size_t cursor = 0;
  auto next = [&](opac::Observation& out) {
    if (!wait_for([&] { return received.size() > cursor; }, kTimeout)) return false;
    out = received[cursor++];
    return true;
  };
  auto reset = [&](uint64_t seed) {
    opac::Reset srv;
    srv.request.seed = seed;
    if (!reset_client.call(srv) || !srv.response.success) return false;
    const uint32_t episode = srv.response.observation.episode;
    opac::Observation o;
    while (next(o)) {  // skip the latched or stale ones before this reset's
      if (o.episode == episode && o.step == 0) {
        g_rec.seen.push_back(o);
        g_rec.reset_seeds.push_back(seed);
        return true;
      }
    }
    return false;
  };

  ASSERT_TRUE(reset(kFirstSeed)) << "the first reset failed";
  ASSERT_GT(g_rec.step_period, 0.0) << "~step_period must be > 0";
  ros::WallRate pace(1.0 / g_rec.step_period);
  std_msgs::Float64MultiArray cmd;
  cmd.data.assign(act_dim, 0.0);
  for (int i = 0; i < g_rec.steps; ++i) {
    if (g_rec.seen.back().terminal || g_rec.seen.back().truncated) {
      ++g_rec.episodes_ended;
      ASSERT_TRUE(reset(kFirstSeed + g_rec.reset_seeds.size())) << "reset " << g_rec.reset_seeds.size() << " failed";
    }
    const opac::Observation last = g_rec.seen.back();
    const bool zeros = g_rec.reset_seeds.size() == 1;
    for (double& v : cmd.data) v = zeros ? 0.0 : uniform(rng);
    pace.sleep();
    command_pub.publish(cmd);
    opac::Observation o;
    ASSERT_TRUE(next(o)) << "no observation answered command " << i;
    ASSERT_EQ(o.episode, last.episode) << "command " << i;
    ASSERT_EQ(o.step, last.step + 1) << "command " << i;
    ASSERT_EQ(o.rejected_commands, last.rejected_commands) << "command " << i << " was refused";
    g_rec.seen.push_back(o);
  }
  if (g_rec.seen.back().terminal || g_rec.seen.back().truncated) ++g_rec.episodes_ended;
  EXPECT_GE(g_rec.episodes_ended, 1) << "no episode ended in " << g_rec.steps << " steps (episode_limit is 100)";

  // Let the last messages reach the recorder (a local TCP hop), then stop it
  // the way `rosnode kill` does; rosbag record closes the bag and renames
  // <bag>.active to <bag>.
  ros::WallDuration(1.0).sleep();
  const std::string recorder_uri = lookup_node(g_rec.recorder);
  ASSERT_FALSE(recorder_uri.empty()) << g_rec.recorder << " is not registered";
  XmlRpc::XmlRpcValue result;
  ASSERT_TRUE(call_node(recorder_uri, "shutdown", {"test_record_bag: recording done"}, result))
      << "the shutdown call to " << g_rec.recorder << " failed";
  ASSERT_TRUE(wait_for([&] { return file_exists(g_rec.bag) && !file_exists(active); }, kTimeout))
      << "the recorder did not close " << g_rec.bag << " (exists: " << file_exists(g_rec.bag)
      << ", .active exists: " << file_exists(active) << ")";
  g_rec.recorded = true;
}

// ===========================================================================
// 2. The bag's contents.
// ===========================================================================
TEST(RecordBag, HoldsTheFiveTopicsWithTheirTypes) {
  REQUIRE_BAG(c);
  const std::map<std::string, std::string> expected = {
      {"/tf", "tf2_msgs/TFMessage"},
      {"/clock", "rosgraph_msgs/Clock"},
      {g_rec.ns + "/joint_states", "sensor_msgs/JointState"},
      {g_rec.ns + "/markers", "visualization_msgs/MarkerArray"},
      {g_rec.ns + "/observation", "opac/Observation"}};
  EXPECT_EQ(c.types, expected);
  EXPECT_FALSE(c.tf.empty());
  EXPECT_FALSE(c.clock.empty());
  EXPECT_FALSE(c.joints.empty());
  EXPECT_FALSE(c.markers.empty());
  EXPECT_FALSE(c.obs.empty());
}

TEST(RecordBag, TfHoldsEveryBodyButTheWorld) {
  REQUIRE_BAG(c);
  const mjModel* m = walker().model();
  std::vector<std::string> frames = body_frames(m);
  ASSERT_EQ(frames.size(), 7u);  // torso, thigh, leg, foot and their left twins
  frames.push_back(opac::scene::kViewFrame);  // the frame rviz follows: the spec's base body, the torso
  const std::set<std::string> expected(frames.begin(), frames.end());
  ASSERT_FALSE(c.tf.empty());
  // visual_rate 50 Hz of simulated time: a message every ceil(0.02 / dt)
  // = 3 control steps, and at every reset and episode end.
  const int every = static_cast<int>(std::ceil(1.0 / (kVisualRate * walker().info().dt) - 1e-9));
  EXPECT_GE(c.tf.size(), static_cast<size_t>(g_rec.steps / every)) << "too few /tf messages";

  std::set<std::string> all;
  ros::Time last_stamp;
  for (size_t i = 0; i < c.tf.size(); ++i) {
    const tf2_msgs::TFMessage& msg = c.tf[i];
    std::set<std::string> children;
    for (const geometry_msgs::TransformStamped& t : msg.transforms) {
      EXPECT_EQ(t.header.frame_id, t.child_frame_id == opac::scene::kViewFrame ? "torso" : "world") << "message " << i;
      EXPECT_TRUE(children.insert(t.child_frame_id).second) << "message " << i << ": " << t.child_frame_id << " twice";
      all.insert(t.child_frame_id);
      const geometry_msgs::Quaternion& q = t.transform.rotation;
      EXPECT_NEAR(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, 1e-6) << "message " << i;
      EXPECT_TRUE(std::isfinite(t.transform.translation.x) && std::isfinite(t.transform.translation.y) &&
                  std::isfinite(t.transform.translation.z))
          << "message " << i;
      EXPECT_GE(t.header.stamp, last_stamp) << "message " << i << ": the stamps went back";
    }
    if (!msg.transforms.empty()) last_stamp = msg.transforms.front().header.stamp;
    EXPECT_EQ(children, expected) << "message " << i << " does not hold every body";
    if (children != expected) break;
  }
  EXPECT_EQ(all, expected);
  EXPECT_EQ(all.count("world"), 0u);
}

TEST(RecordBag, ATrainingSimsFramesNeverMixWithThePlayedRobots) {
  // A training sim publishes on the same /tf (record_bag.test's /train/sim,
  // as train.launch's, frame_prefix train/): its frames are all train/...,
  // and none of the played robot's frames comes from it.
  REQUIRE_BAG(c);
  ASSERT_FALSE(c.other_tf.empty()) << "the training sim's /tf was not recorded: the test proves nothing";
  std::set<std::string> played, trained;
  for (const auto& msg : c.tf)
    for (const auto& t : msg.transforms) played.insert(t.child_frame_id);
  for (const auto& msg : c.other_tf) {
    for (const auto& t : msg.transforms) {
      EXPECT_EQ(t.child_frame_id.rfind("train/", 0), 0u) << t.child_frame_id;
      trained.insert(t.child_frame_id);
    }
  }
  for (const std::string& f : trained) EXPECT_EQ(played.count(f), 0u) << f << " comes from both sims";
  EXPECT_EQ(trained.count(std::string("train/") + opac::scene::kViewFrame), 1u);
}

TEST(RecordBag, TfAtTheResetMatchesTheModel) {
  REQUIRE_BAG(c);
  ASSERT_FALSE(g_rec.seen.empty());
  const ros::Time reset_stamp = g_rec.seen.front().header.stamp;
  const tf2_msgs::TFMessage* at_reset = nullptr;
  for (const tf2_msgs::TFMessage& msg : c.tf) {
    if (!msg.transforms.empty() && msg.transforms.front().header.stamp == reset_stamp) at_reset = &msg;
  }
  ASSERT_NE(at_reset, nullptr) << "no /tf message at the first reset's stamp " << reset_stamp;
  // The same reset in process: the bodies' poses are the sim's.
  std::unique_ptr<opac::MujocoTask> task = opac::make_task("walker2d");
  task->reset(kFirstSeed);
  const tf2_msgs::TFMessage expected =
      opac::scene::make_body_transforms(task->model(), task->data(), reset_stamp, "", "world", task->base_body());
  ASSERT_EQ(at_reset->transforms.size(), expected.transforms.size());
  for (size_t i = 0; i < expected.transforms.size(); ++i) {
    const geometry_msgs::TransformStamped& got = at_reset->transforms[i];
    const geometry_msgs::TransformStamped& want = expected.transforms[i];
    EXPECT_EQ(got.child_frame_id, want.child_frame_id);
    EXPECT_NEAR(got.transform.translation.x, want.transform.translation.x, 1e-9) << want.child_frame_id;
    EXPECT_NEAR(got.transform.translation.y, want.transform.translation.y, 1e-9) << want.child_frame_id;
    EXPECT_NEAR(got.transform.translation.z, want.transform.translation.z, 1e-9) << want.child_frame_id;
    EXPECT_NEAR(got.transform.rotation.w, want.transform.rotation.w, 1e-9) << want.child_frame_id;
    EXPECT_NEAR(got.transform.rotation.y, want.transform.rotation.y, 1e-9) << want.child_frame_id;
  }
}

TEST(RecordBag, MarkersHoldEveryGeom) {
  REQUIRE_BAG(c);
  const mjModel* m = walker().model();
  ASSERT_EQ(m->ngeom, 8);  // the floor and 7 capsules
  int capsules = 0;
  for (int g = 0; g < m->ngeom; ++g) capsules += m->geom_type[g] == mjGEOM_CAPSULE;
  ASSERT_EQ(capsules, 7);
  ASSERT_EQ(expected_marker_count(m), 22);
  const visualization_msgs::MarkerArray expected = opac::scene::make_geom_markers(m, "", "world", ros::Time());
  ASSERT_EQ(expected.markers.size(), 22u);

  std::set<std::string> body_frame_set;
  for (const std::string& f : body_frames(m)) body_frame_set.insert(f);
  ASSERT_FALSE(c.markers.empty());
  for (size_t i = 0; i < c.markers.size(); ++i) {
    const visualization_msgs::MarkerArray& array = c.markers[i];
    ASSERT_EQ(array.markers.size(), expected.markers.size()) << "array " << i;
    std::set<int> ids;
    std::set<std::string> frames;
    for (size_t k = 0; k < array.markers.size(); ++k) {
      const visualization_msgs::Marker& got = array.markers[k];
      const visualization_msgs::Marker& want = expected.markers[k];
      ids.insert(got.id);
      frames.insert(got.header.frame_id);
      EXPECT_EQ(got.ns, "geoms");
      EXPECT_EQ(got.id, want.id);
      EXPECT_EQ(got.type, want.type) << "marker " << k;
      EXPECT_EQ(got.action, visualization_msgs::Marker::ADD);
      EXPECT_TRUE(got.frame_locked);
      EXPECT_EQ(got.header.frame_id, want.header.frame_id) << "marker " << k;
      EXPECT_DOUBLE_EQ(got.scale.x, want.scale.x) << "marker " << k;
      EXPECT_DOUBLE_EQ(got.scale.y, want.scale.y) << "marker " << k;
      EXPECT_DOUBLE_EQ(got.scale.z, want.scale.z) << "marker " << k;
      EXPECT_DOUBLE_EQ(got.pose.position.z, want.pose.position.z) << "marker " << k;
      EXPECT_GT(got.color.a, 0.0f) << "marker " << k;
    }
    EXPECT_EQ(ids.size(), array.markers.size()) << "array " << i << ": ids repeat";
    // The floor in world, every body of the walker carries geoms.
    std::set<std::string> want_frames = body_frame_set;
    want_frames.insert("world");
    EXPECT_EQ(frames, want_frames) << "array " << i;
  }
  // Markers at every reset and at 2 Hz of simulated time.
  EXPECT_GE(c.markers.size(), g_rec.reset_seeds.size());
}

TEST(RecordBag, ClockIsStrictlyIncreasingAndTicksWithEveryObservation) {
  REQUIRE_BAG(c);
  ASSERT_GE(c.clock.size(), 2u);
  for (size_t i = 1; i < c.clock.size(); ++i) {
    ASSERT_GT(c.clock[i].clock, c.clock[i - 1].clock) << "/clock message " << i << " does not go forward";
  }
  // One tick per reset and per step: from the first reset on, the clock is
  // exactly the stamps of the observations the test saw.
  size_t start = 0;
  while (start < c.clock.size() && c.clock[start].clock < g_rec.seen.front().header.stamp) ++start;
  ASSERT_EQ(c.clock.size() - start, g_rec.seen.size()) << "the bag lacks /clock ticks";
  for (size_t i = 0; i < g_rec.seen.size(); ++i) {
    ASSERT_EQ(c.clock[start + i].clock, g_rec.seen[i].header.stamp) << "tick " << i;
  }
}

TEST(RecordBag, JointStatesHoldEveryHingeAndSlideJoint) {
  REQUIRE_BAG(c);
  const mjModel* m = walker().model();
  const std::vector<int> ids = opac::scene::state_joint_ids(m);
  std::vector<std::string> names;
  for (int j : ids) names.push_back(opac::scene::joint_name(m, j));
  ASSERT_EQ(names.size(), 9u);  // rootz, rootx, rooty and six hinges
  ASSERT_FALSE(c.joints.empty());
  ros::Time last;
  for (size_t i = 0; i < c.joints.size(); ++i) {
    const sensor_msgs::JointState& js = c.joints[i];
    ASSERT_EQ(js.name, names) << "joint_states " << i;
    ASSERT_EQ(js.position.size(), names.size());
    ASSERT_EQ(js.velocity.size(), names.size());
    ASSERT_EQ(js.effort.size(), names.size());
    EXPECT_GE(js.header.stamp, last) << "joint_states " << i << ": the stamps went back";
    last = js.header.stamp;
  }
  // As many as tf (both at visual_rate), give or take the first and last.
  EXPECT_NEAR(static_cast<double>(c.joints.size()), static_cast<double>(c.tf.size()), 2.0);
}

TEST(RecordBag, ObservationsAreEveryOneTheDriverSaw) {
  REQUIRE_BAG(c);
  const long first = first_seen_in_bag(c);
  ASSERT_GE(first, 0) << "the bag lacks the observation of the first reset";
  ASSERT_EQ(c.obs.size() - static_cast<size_t>(first), g_rec.seen.size())
      << "the bag holds " << c.obs.size() - first << " observations from the first reset on, the driver saw "
      << g_rec.seen.size();
  for (size_t i = 0; i < g_rec.seen.size(); ++i) {
    const opac::Observation& got = c.obs[first + i];
    const opac::Observation& want = g_rec.seen[i];
    ASSERT_EQ(got.episode, want.episode) << "observation " << i;
    ASSERT_EQ(got.step, want.step) << "observation " << i;
    ASSERT_EQ(got.header.stamp, want.header.stamp) << "observation " << i;
    ASSERT_EQ(got.observation, want.observation) << "observation " << i;
    ASSERT_EQ(got.reward, want.reward) << "observation " << i;
    ASSERT_EQ(got.terminal, want.terminal) << "observation " << i;
    ASSERT_EQ(got.truncated, want.truncated) << "observation " << i;
  }
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_record_bag");
  ros::NodeHandle pnh("~");
  pnh.getParam("bag", g_rec.bag);
  pnh.param<std::string>("sim", g_rec.sim, g_rec.sim);
  pnh.param<std::string>("recorder", g_rec.recorder, g_rec.recorder);
  pnh.param<int>("steps", g_rec.steps, g_rec.steps);
  pnh.param<double>("step_period", g_rec.step_period, g_rec.step_period);
  pnh.param<bool>("keep_bag", g_rec.keep_bag, g_rec.keep_bag);
  // The sim's namespace is the one its node name lives in (/play/sim -> /play).
  g_rec.ns = g_rec.sim.substr(0, g_rec.sim.rfind('/'));
  const int rc = RUN_ALL_TESTS();
  if (!g_rec.keep_bag && !g_rec.bag.empty() && rc == 0) {
    std::remove(g_rec.bag.c_str());
  } else if (!g_rec.bag.empty()) {
    std::printf("test_record_bag: the bag is kept at %s\n", g_rec.bag.c_str());
  }
  return rc;
}
