#!/usr/bin/python3
"""Drives Walker2d with uniform random actions through opac.SimEnv and prints its steps/s.

    roslaunch opac sim.launch task:=walker2d              # a lockstep sim in namespace sim
    examples/random_walker2d.py --steps 20000

Each episode ends when the walker falls (or at the episode limit) and the
next starts at once. What it measures is the lockstep round trip from
Python: one command published, one observation back, per step. With
--bench it prints the line of `./opac bench ros` instead:
`bench ros client=python task=walker2d steps_per_s=<x>`.
"""
import argparse
import time

import rospy

import opac


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ns", default="sim", help="the sim's namespace (default sim)")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--bench", action="store_true", help="print one benchmark line")
    args = p.parse_args(rospy.myargv()[1:])  # without the ROS arguments roslaunch adds

    env = opac.SimEnv(args.ns)
    env.action_space.seed(args.seed)
    env.reset(seed=args.seed)
    episodes, start = 1, time.perf_counter()
    for step in range(1, args.steps + 1):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
            episodes += 1
        if not args.bench and step % 5000 == 0:
            print("%d steps, %d episodes, %.0f steps/s" % (step, episodes, step / (time.perf_counter() - start)))
    rate = args.steps / (time.perf_counter() - start)
    if args.bench:
        print("bench ros client=python task=%s steps_per_s=%.0f" % (env.task, rate), flush=True)
    else:
        print("%s: %d random steps in %d episodes, %.0f steps/s" % (env.task, args.steps, episodes, rate))
    env.close()


if __name__ == "__main__":
    main()
