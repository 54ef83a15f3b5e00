#pragma once
// A rostest's client of one opac_agent: its services and its status topic,
// served by the global callback queue (see ros_test_support.hpp's wait_for),
// and the comparisons the agent tests share.

#include <gtest/gtest.h>
#include <opac/Evaluate.h>
#include <opac/LoadCheckpoint.h>
#include <opac/SaveCheckpoint.h>
#include <opac/Status.h>
#include <opac/Train.h>
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "ros_test_support.hpp"

namespace opac_test {

constexpr double kAgentStartupTimeout = 90.0;  // wall seconds for the nodes to come up
constexpr double kAgentTimeout = 30.0;         // wall seconds for any one condition

// Exact (bit for bit) equality of two vectors of doubles.
inline bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

inline std::string describe(const std::vector<double>& v) {
  std::ostringstream o;
  o.precision(17);
  o << "[";
  for (size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
  o << "]";
  return o.str();
}

inline std::string describe(const opac::Status& s) {
  std::ostringstream o;
  o << "status: task " << s.task << ", preset " << s.preset << ", " << s.state << ", step " << s.step
    << "/" << s.total_steps << ", updates " << s.updates << ", last evaluation @" << s.last_evaluation_step;
  return o.str();
}

// Expects two evaluation answers to hold the same episodes, bit for bit.
inline void expect_same_episodes(const opac::Evaluate::Response& a, const opac::Evaluate::Response& b) {
  EXPECT_TRUE(bitwise_equal(a.returns, b.returns)) << describe(a.returns) << " vs " << describe(b.returns);
  EXPECT_EQ(a.lengths, b.lengths);
}

// Checks an evaluation answer of `episodes` episodes of inverted_pendulum:
// one return and length per episode, the return of an episode is its length
// (reward 1 per step), mean and (population) std agree with the returns.
inline void check_evaluation(const opac::Evaluate::Response& r, size_t episodes, int episode_limit = 1000) {
  ASSERT_TRUE(r.success) << r.message;
  ASSERT_EQ(r.returns.size(), episodes);
  ASSERT_EQ(r.lengths.size(), episodes);
  double sum = 0;
  for (size_t i = 0; i < episodes; ++i) {
    EXPECT_GE(r.lengths[i], 1u);
    EXPECT_LE(r.lengths[i], static_cast<uint32_t>(episode_limit));
    EXPECT_EQ(r.returns[i], static_cast<double>(r.lengths[i])) << "episode " << i;
    sum += r.returns[i];
  }
  const double mean = sum / static_cast<double>(episodes);
  double sq = 0;
  for (double x : r.returns) sq += (x - mean) * (x - mean);
  const double std = std::sqrt(sq / static_cast<double>(episodes));
  EXPECT_NEAR(r.mean, mean, 1e-9 * std::max(1.0, std::abs(mean)));
  EXPECT_NEAR(r.std, std, 1e-9 * std::max(1.0, std));
  EXPECT_GE(r.std, 0.0);
  EXPECT_FALSE(r.message.empty());
}

inline std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// ===========================================================================
// A client of one agent: its four services and its status topic.
// ===========================================================================
class AgentClient {
 public:
  explicit AgentClient(const std::string& service_namespace) : ns_(service_namespace) {
    ros::NodeHandle nh(ns_);
    train_ = nh.serviceClient<opac::Train>("train");
    evaluate_ = nh.serviceClient<opac::Evaluate>("evaluate");
    save_ = nh.serviceClient<opac::SaveCheckpoint>("save_checkpoint");
    load_ = nh.serviceClient<opac::LoadCheckpoint>("load_checkpoint");
    status_sub_ = nh.subscribe<opac::Status>("status", 100, [this](const opac::Status::ConstPtr& m) {
      status_ = *m;
      ++status_count_;
    });
  }

  const std::string& ns() const { return ns_; }

  // Waits until the services answer and a first status has arrived.
  bool connect() {
    for (ros::ServiceClient* c : {&train_, &evaluate_, &save_, &load_}) {
      if (!c->waitForExistence(ros::Duration(kAgentStartupTimeout))) return false;
    }
    return wait_for([this] { return status_count_ > 0; }, kAgentStartupTimeout);
  }

  // The calls: each expects the transport to work (the node to be up).
  opac::Train::Response train(uint64_t steps) {
    opac::Train srv;
    srv.request.steps = steps;
    EXPECT_TRUE(train_.call(srv)) << ns_ << "/train did not answer";
    return srv.response;
  }
  opac::Evaluate::Response evaluate(uint32_t episodes) {
    opac::Evaluate srv;
    srv.request.episodes = episodes;
    EXPECT_TRUE(evaluate_.call(srv)) << ns_ << "/evaluate did not answer";
    return srv.response;
  }
  opac::SaveCheckpoint::Response save(const std::string& path, bool include_replay_buffer = false) {
    opac::SaveCheckpoint srv;
    srv.request.path = path;
    srv.request.include_replay_buffer = include_replay_buffer;
    EXPECT_TRUE(save_.call(srv)) << ns_ << "/save_checkpoint did not answer";
    return srv.response;
  }
  opac::LoadCheckpoint::Response load(const std::string& path) {
    opac::LoadCheckpoint srv;
    srv.request.path = path;
    EXPECT_TRUE(load_.call(srv)) << ns_ << "/load_checkpoint did not answer";
    return srv.response;
  }

  // Waits for a status published from now on that satisfies `condition`;
  // returns false (the last status stays in status()) on a timeout.
  bool wait_status(const std::function<bool(const opac::Status&)>& condition, double timeout = kAgentTimeout) {
    const ros::Time since = ros::Time::now();
    return wait_for(
        [&] { return status_count_ > 0 && status_.header.stamp >= since && condition(status_); }, timeout);
  }
  // The first status published from now on.
  opac::Status fresh_status() {
    EXPECT_TRUE(wait_status([](const opac::Status&) { return true; })) << "no status on " << ns_ << "/status";
    return status_;
  }
  const opac::Status& status() const { return status_; }

 private:
  std::string ns_;
  ros::ServiceClient train_, evaluate_, save_, load_;
  ros::Subscriber status_sub_;
  opac::Status status_;
  uint64_t status_count_ = 0;
};

}  // namespace opac_test
