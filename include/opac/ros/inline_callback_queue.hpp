// A callback "queue" that queues nothing: roscpp's call to add a callback
// runs it at once, in the thread that delivers the message.
//
// The lockstep loop hands a step from thread to thread: the trainer publishes
// a command, the sim steps and publishes an observation, the agent checks it
// and wakes the trainer. With ordinary queues every message is a hand-over to
// a spinner thread, and on two busy cores each one waits for a core (see the
// README's Speed section). On this queue a subscription's callback runs in
// the thread that delivered the message instead:
//   - in one process (nodelets, messages passed as pointers), the publisher's
//     own thread: a command published by the trainer runs the sim's step and
//     the agent's observation check before publish() returns, with no
//     hand-over at all;
//   - between processes, roscpp's network thread, which read the message: one
//     hand-over fewer on each side.
//
// roscpp calls addCallback with the subscription's callback lock held, so a
// subscription's callbacks still run one at a time, in the order the
// messages came; the callback must not shut its own subscription down, and
// must guard state it shares with callbacks of other queues (the sim node
// takes its mutex). Callbacks should be short: the delivering thread (the
// publisher, or the network thread of the whole process) waits for them.
#pragma once

#include <ros/callback_queue_interface.h>

#include <thread>

namespace opac {

class InlineCallbackQueue : public ros::CallbackQueueInterface {
 public:
  // Stateless: one instance serves every subscription of the process.
  static InlineCallbackQueue& instance() {
    static InlineCallbackQueue queue;
    return queue;
  }

  void addCallback(const ros::CallbackInterfacePtr& callback, uint64_t /*owner_id*/) override {
    // TryAgain means another thread is inside this subscription's callback
    // (possible only if it was also served by a queue); the message waits in
    // the subscription until the call that follows, so retry until it runs.
    while (callback->call() == ros::CallbackInterface::TryAgain) std::this_thread::yield();
  }

  // Nothing is ever pending.
  void removeByID(uint64_t /*owner_id*/) override {}
};

}  // namespace opac
