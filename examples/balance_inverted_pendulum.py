#!/usr/bin/python3
"""Balances InvertedPendulum with a hand-written linear controller, through opac.SimEnv.

    roslaunch opac sim.launch task:=inverted_pendulum     # a lockstep sim in namespace sim
    examples/balance_inverted_pendulum.py --episodes 3

The observation is (cart position, pole angle, cart velocity, pole angular
velocity); the action, in [-1, 1], is the force on the cart (x 3 N). The
controller pushes the cart under the pole: a state-feedback law
u = K . obs, clipped to [-1, 1]. A balanced episode lasts the episode limit
(1000 steps, return 1000).
"""
import argparse

import numpy as np
import rospy

import opac

# Feedback gains on (x, angle, x velocity, angular velocity).
GAINS = np.array([0.5, 5.0, 0.5, 1.0])


def controller(obs):
    return np.clip(GAINS @ obs, -1.0, 1.0) * np.ones(1)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ns", default="sim", help="the sim's namespace (default sim)")
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    args = p.parse_args(rospy.myargv()[1:])  # without ROS remappings (__ns:=...)

    env = opac.SimEnv(args.ns)
    if env.task != "inverted_pendulum":
        raise SystemExit("the sim in %s runs %s, not inverted_pendulum" % (env.namespace, env.task))
    obs, _ = env.reset(seed=args.seed)
    for episode in range(1, args.episodes + 1):
        total, steps, terminated, truncated = 0.0, 0, False, False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, _ = env.step(controller(obs))
            total += reward
            steps += 1
        print("episode %d: %d steps, return %.1f, %s" % (episode, steps, total,
                                                          "fell" if terminated else "balanced to the limit"))
        obs, _ = env.reset()
    env.close()


if __name__ == "__main__":
    main()
