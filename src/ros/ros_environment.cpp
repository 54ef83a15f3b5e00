#include "opac/ros/ros_environment.hpp"

#include <boost/bind/bind.hpp>
#include <boost/make_shared.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "opac/GetTaskInfo.h"
#include "opac/Reset.h"
#include "opac/ros/inline_callback_queue.hpp"
#include "opac/ros/task_messages.hpp"
#include "opac/util/printable.hpp"

namespace opac {
namespace {

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// Calls the sim's service `name` through `client` until a call goes through
// or `deadline` passes; false then. A sim that has just come back can still
// be registered under the one that left: a sim nodelet reloaded into the same
// manager has the same address, so waitForService's probe succeeds while the
// call reaches no service. Each retry waits for the service again and makes
// a new client (persistent or not, as `persistent`).
template <class Service>
bool call_until(ros::NodeHandle& nh, ros::ServiceClient& client, const std::string& name, bool persistent,
                Service& srv, ros::WallTime deadline) {
  constexpr double kRetryS = 0.05;
  while (!client.call(srv)) {
    const double left = (deadline - ros::WallTime::now()).toSec();
    if (left <= 0.0 || !ros::ok()) return false;
    ros::WallDuration(std::min(kRetryS, left)).sleep();
    const double wait = std::max(0.0, (deadline - ros::WallTime::now()).toSec());
    ros::service::waitForService(nh.resolveName(name), ros::Duration(wait));
    client = nh.serviceClient<Service>(name, persistent);
  }
  return true;
}

}  // namespace

RosEnvironment::RosEnvironment(const ros::NodeHandle& parent, const std::string& sim_namespace, double timeout_s)
    : namespace_(sim_namespace), timeout_s_(timeout_s), nh_(parent, sim_namespace) {
  nh_.setCallbackQueue(&queue_);
  reset_client_ = nh_.serviceClient<opac::Reset>("reset", true);
  info_client_ = nh_.serviceClient<opac::GetTaskInfo>("get_task_info");
  read_task_info(timeout_s);
  obs_.assign(info_.obs_dim, 0.0);

  command_pub_ = nh_.advertise<std_msgs::Float64MultiArray>(
      "command", 1, ros::SubscriberStatusCallback(),
      [this](const ros::SingleSubscriberPublisher& link) { on_command_disconnect(link); });
  subscribe();
  spinner_ = std::make_unique<ros::AsyncSpinner>(1, &queue_);
  spinner_->start();
  wait_for_connections(timeout_s);
}

void RosEnvironment::on_command_disconnect(const ros::SingleSubscriberPublisher& link) {
  std::lock_guard<std::mutex> lock(inbox_mutex_);
  if (link.getSubscriberName() == sim_node_) sim_gone_ = true;
}

void RosEnvironment::subscribe() {
  // Checked in the thread that delivers each observation (see
  // inline_callback_queue.hpp): from a sim in this process, the trainer's own
  // publish of the command; from another process, the network thread that
  // read it. No queue, so none is dropped, however many strangers publish.
  ros::SubscribeOptions options;
  options.initByFullCallbackType<const ros::MessageEvent<opac::Observation const>&>(
      "observation", kObservationQueue, boost::bind(&RosEnvironment::on_observation, this, boost::placeholders::_1));
  options.transport_hints = ros::TransportHints().tcpNoDelay();
  options.callback_queue = &InlineCallbackQueue::instance();
  observation_sub_ = nh_.subscribe(options);
}

RosEnvironment::~RosEnvironment() {
  if (spinner_) spinner_->stop();
  observation_sub_.shutdown();
}

void RosEnvironment::read_task_info(double timeout_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  if (!ros::service::waitForService(nh_.resolveName("get_task_info"), ros::Duration(timeout_s)) ||
      !ros::service::waitForService(nh_.resolveName("reset"), ros::Duration(timeout_s))) {
    throw std::runtime_error("no mujoco_sim answers in namespace '" + nh_.getNamespace() + "' within " +
                             std::to_string(timeout_s) + " s");
  }
  opac::GetTaskInfo srv;
  if (!call_until(nh_, info_client_, "get_task_info", false, srv, deadline) || !srv.response.success) {
    throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' did not give its task info");
  }
  const auto& r = srv.response;
  if (r.mode != "lockstep") {
    throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' runs in " + printable(r.mode) +
                             " mode; training and evaluation need lockstep");
  }
  if (r.node.empty()) throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' does not name its node");
  {
    std::lock_guard<std::mutex> lock(inbox_mutex_);
    sim_node_ = r.node;
  }
  if (!info_.name.empty()) {
    if (r.task != info_.name || static_cast<int>(r.obs_dim) != info_.obs_dim ||
        static_cast<int>(r.act_dim) != info_.act_dim) {
      throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' came back with task " + printable(r.task) +
                               ", it ran " + info_.name + " before");
    }
    return;
  }
  info_ = from_message(r);
}

bool RosEnvironment::connected() const {
  return command_pub_.getNumSubscribers() > 0 && observation_sub_.getNumPublishers() > 0;
}

void RosEnvironment::wait_for_connections(double timeout_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (!connected()) {
    if (ros::WallTime::now() > deadline || !ros::ok()) {
      throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' did not connect to command/observation");
    }
    ros::WallDuration(0.01).sleep();
  }
}

RejectedObservations RosEnvironment::rejected() const {
  RejectedObservations r;
  r.wrong_publisher = wrong_publisher_.load();
  r.bad_size = bad_size_.load();
  r.non_finite = non_finite_.load();
  r.out_of_sequence = out_of_sequence_.load();
  return r;
}

void RosEnvironment::refuse(std::atomic<uint64_t>& counter, const std::string& why, const std::string& publisher) {
  counter.fetch_add(1);
  ROS_WARN_THROTTLE(5.0, "opac_agent: refused an observation on %s/observation from %s: %s (%llu refused so far)",
                    nh_.getNamespace().c_str(), printable(publisher).c_str(), why.c_str(),
                    static_cast<unsigned long long>(rejected().total()));
}

void RosEnvironment::on_observation(const ros::MessageEvent<opac::Observation const>& event) {
  const opac::Observation::ConstPtr& msg = event.getConstMessage();
  const std::string& publisher = event.getPublisherName();
  std::string sim_node;
  {
    std::lock_guard<std::mutex> lock(inbox_mutex_);
    sim_node = sim_node_;
  }
  if (publisher != sim_node) return refuse(wrong_publisher_, "not published by the sim node " + sim_node, publisher);
  if (msg->observation.size() != static_cast<size_t>(info_.obs_dim)) {
    return refuse(bad_size_,
                  std::to_string(msg->observation.size()) + " values, the task has " + std::to_string(info_.obs_dim),
                  publisher);
  }
  if (!all_finite(msg->observation) || !std::isfinite(msg->reward) || (msg->terminal && msg->truncated)) {
    return refuse(non_finite_, "NaN or Inf values, or both terminal and truncated", publisher);
  }
  {
    std::lock_guard<std::mutex> lock(inbox_mutex_);
    inbox_.push_back(msg);
  }
  inbox_ready_.notify_one();
}

opac::Observation::ConstPtr RosEnvironment::next_observation(ros::WallDuration wait) {
  std::unique_lock<std::mutex> lock(inbox_mutex_);
  if (inbox_.empty()) {
    inbox_ready_.wait_for(lock, std::chrono::nanoseconds(wait.toNSec()), [this] { return !inbox_.empty(); });
  }
  if (inbox_.empty()) return nullptr;
  opac::Observation::ConstPtr msg = inbox_.front();
  inbox_.pop_front();
  return msg;
}

void RosEnvironment::clear_inbox() {
  std::lock_guard<std::mutex> lock(inbox_mutex_);
  inbox_.clear();
}

void RosEnvironment::lost(const std::string& why) {
  interrupted_ = true;
  started_ = false;
  over_ = true;
  clear_inbox();
  count_interruption();
  const std::string message = "the sim in '" + nh_.getNamespace() + "' went away during step " +
                              std::to_string(steps_ + 1) + " of its episode " + std::to_string(episode_) + " (" +
                              why + "); the step is dropped and the next episode waits up to " +
                              std::to_string(static_cast<int>(timeout_s_)) + " s for the sim to come back";
  ROS_WARN("opac_agent: %s", message.c_str());
  throw EnvironmentInterrupted(message);
}

void RosEnvironment::count_interruption() {
  if (outage_counted_) return;
  outage_counted_ = true;
  interruptions_.fetch_add(1);
}

const std::vector<double>& RosEnvironment::reset(uint64_t seed) {
  if (interrupted_ || sim_gone_ || !connected()) {
    // Gone between episodes (not noticed by a step): counted here.
    if (!interrupted_ && sim_gone_) count_interruption();
    ROS_WARN("opac_agent: waiting up to %.0f s for the sim in '%s'", timeout_s_, nh_.getNamespace().c_str());
    read_task_info(timeout_s_);
    reset_client_ = nh_.serviceClient<opac::Reset>("reset", true);
    wait_for_connections(timeout_s_);
    // Connected again: a notice of the old sim's leaving that came while
    // waiting is old news.
    sim_gone_ = false;
    if (interrupted_) ROS_INFO("opac_agent: the sim in '%s' is back; starting a new episode", nh_.getNamespace().c_str());
    interrupted_ = false;
  }
  opac::Reset srv;
  srv.request.seed = seed;
  // A persistent connection may have dropped: call_until retries on new ones.
  if (!call_until(nh_, reset_client_, "reset", true, srv, ros::WallTime::now() + ros::WallDuration(timeout_s_))) {
    throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' did not reset within " +
                             std::to_string(timeout_s_) + " s");
  }
  if (!srv.response.success) {
    throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' refused reset: " +
                             printable(srv.response.message));
  }
  const auto& o = srv.response.observation;
  if (o.observation.size() != static_cast<size_t>(info_.obs_dim) || !all_finite(o.observation)) {
    throw std::runtime_error("the sim's first observation has " + std::to_string(o.observation.size()) +
                             " values (expected " + std::to_string(info_.obs_dim) + " finite ones)");
  }
  obs_ = o.observation;
  episode_ = o.episode;
  rejected_ = o.rejected_commands;
  steps_ = 0;
  started_ = true;
  over_ = false;
  clear_inbox();
  return obs_;
}

StepResult RosEnvironment::step(const std::vector<double>& action) {
  const std::string problem = action_problem(info_, action);
  if (!problem.empty()) throw std::invalid_argument(problem);
  if (!started_) throw std::logic_error("step before reset");
  if (over_) throw std::logic_error("the episode is over; call reset first");
  if (sim_gone_ || !connected()) lost("its node is gone");
  // A fresh message, never changed once published: a sim in this process (a
  // nodelet) gets this very object, without serialisation.
  const auto command = boost::make_shared<std_msgs::Float64MultiArray>();
  command->data = action;
  command_pub_.publish(command);

  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s_);
  ros::WallTime ask_again = ros::WallTime::now() + ros::WallDuration(kResubscribeS);
  for (;;) {
    if (ros::WallTime::now() > ask_again) {
      ROS_WARN_THROTTLE(5.0, "opac_agent: no answer from the sim in '%s' for %.1f s; subscribing to its observation "
                        "anew for its last one", nh_.getNamespace().c_str(), kResubscribeS);
      subscribe();
      wait_for_connections(timeout_s_);
      ask_again = ros::WallTime::now() + ros::WallDuration(kResubscribeS);
    }
    const ros::WallDuration left = deadline - ros::WallTime::now();
    if (left <= ros::WallDuration(0) || !ros::ok()) {
      throw std::runtime_error("no observation from the sim in '" + nh_.getNamespace() + "' within " +
                               std::to_string(timeout_s_) + " s");
    }
    const opac::Observation::ConstPtr msg = next_observation(std::min(left, ros::WallDuration(kLossPollS)));
    if (!msg) {
      if (sim_gone_ || !connected()) lost("its node is gone");
      continue;
    }
    if (msg->episode < episode_) continue;  // late news of an earlier episode
    const bool next = msg->episode == episode_ && msg->step == static_cast<uint32_t>(steps_ + 1);
    const bool echo = msg->episode == episode_ && msg->step == static_cast<uint32_t>(steps_);
    if (next) {
      obs_ = msg->observation;
      rejected_ = msg->rejected_commands;
      ++steps_;
      outage_counted_ = false;  // the sim answers: any outage is over
      const StepResult result = step_result(*msg);
      over_ = result.done();
      return result;
    }
    if (echo) {
      // The current step again: the sim's answer to a command it refused.
      if (msg->rejected_commands > rejected_) {
        rejected_ = msg->rejected_commands;
        throw std::runtime_error("the sim in '" + nh_.getNamespace() + "' refused the command");
      }
      continue;
    }
    refuse(out_of_sequence_,
           "episode " + std::to_string(msg->episode) + " step " + std::to_string(msg->step) + ", expected episode " +
               std::to_string(episode_) + " step " + std::to_string(steps_ + 1),
           "the sim node");
  }
}

}  // namespace opac
