#!/usr/bin/env python3
"""A robot's latency and noise, from a bag of its joint states (docs/your_robot.md#before-the-real-robot).

    rosrun opac joint_state_report.py BAG [--joint-states /joint_states]
                                          [--command /arm_controller/command]
                                          [--mode effort|position] [--max-lag 10]

Prints: the joint states' period and jitter; their age on arrival (the
bag's record time minus the header stamp), when the driver stamps them;
each joint's position noise (the std of the second differences over
sqrt(6): white noise of std s gives second differences of std s sqrt(6),
and a smooth motion adds little at a driver's rate); and with --command
(a std_msgs/Float64MultiArray, one value per joint in --joints' order, by
default the joint states' first names), the lag in joint-state periods at
which the commands best explain the motion: the largest correlation of
each command with its joint's acceleration (effort) or position (position)
that many periods later. That lag is the latency to randomise around
(the spec's action_latency).
"""
import argparse
import math
import sys


def mean_std(xs):
    m = sum(xs) / len(xs)
    return m, math.sqrt(sum((x - m) ** 2 for x in xs) / len(xs))


def period_stats(stamps):
    """(mean, std, max) of the differences of increasing times."""
    d = [b - a for a, b in zip(stamps, stamps[1:])]
    if not d:
        raise ValueError("fewer than two joint states")
    m, s = mean_std(d)
    return m, s, max(d)


def position_noise(q):
    """The std of white noise on a smooth series: std of its second differences / sqrt(6)."""
    d2 = [q[i + 1] - 2 * q[i] + q[i - 1] for i in range(1, len(q) - 1)]
    if len(d2) < 2:
        raise ValueError("fewer than four positions")
    return mean_std(d2)[1] / math.sqrt(6.0)


def correlation(x, y):
    mx, sx = mean_std(x)
    my, sy = mean_std(y)
    if sx == 0 or sy == 0:
        return 0.0
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / (len(x) * sx * sy)


def best_lag(command, response, max_lag):
    """The lag L (0..max_lag samples) maximising corr(command[t], response[t + L]), and that correlation."""
    best = (0, -2.0)
    for lag in range(0, max_lag + 1):
        n = len(command) - lag
        if n < 3:
            break
        c = correlation(command[:n], response[lag:lag + n])
        if c > best[1]:
            best = (lag, c)
    return best


def held(times, values, at):
    """values (given at increasing `times`) held until the next: their value at each of `at` (None before the first)."""
    out, k = [], -1
    for t in at:
        while k + 1 < len(times) and times[k + 1] <= t:
            k += 1
        out.append(values[k] if k >= 0 else None)
    return out


def read_bag(path, joint_topic, command_topic):
    import rosbag
    states, commands = [], []
    with rosbag.Bag(path) as bag:
        for topic, msg, t in bag.read_messages(topics=[joint_topic] + ([command_topic] if command_topic else [])):
            if topic == joint_topic:
                states.append((t.to_sec(), msg.header.stamp.to_sec(), list(msg.name), list(msg.position)))
            else:
                commands.append((t.to_sec(), list(msg.data)))
    if len(states) < 4:
        raise SystemExit("joint_state_report: %s has %d messages on %s; it needs at least 4" % (path, len(states), joint_topic))
    return states, commands


def report(states, commands, joints, mode, max_lag):
    lines = []
    received = [s[0] for s in states]
    period, jitter, longest = period_stats(received)
    lines.append("joint states: %d, period %.2f ms (std %.2f ms, longest %.2f ms), %.1f Hz"
                 % (len(states), 1e3 * period, 1e3 * jitter, 1e3 * longest, 1 / period))
    stamped = [(r, h) for r, h, _, _ in states if h > 0]
    if stamped:
        age = [r - h for r, h in stamped]
        m, s = mean_std(age)
        lines.append("age on arrival (record time - header stamp): mean %.2f ms, std %.2f ms, max %.2f ms"
                     % (1e3 * m, 1e3 * s, 1e3 * max(age)))
    else:
        lines.append("age on arrival: the joint states carry no header stamps")
    names = states[0][2]
    joints = joints or names
    series = {}
    for j in joints:
        if j not in names:
            raise SystemExit("joint_state_report: no joint %s in the joint states (they name %s)" % (j, ", ".join(names)))
        series[j] = [s[3][s[2].index(j)] for s in states]
        lines.append("  %s: position noise %.3g (std)" % (j, position_noise(series[j])))
    if commands:
        lags = []
        for k, j in enumerate(joints):
            if k >= len(commands[0][1]):
                break
            cmd = held([c[0] for c in commands], [c[1][k] for c in commands], received)
            start = next(i for i, c in enumerate(cmd) if c is not None)
            q = series[j][start:]
            c = cmd[start:]
            if mode == "effort":
                response = [q[i + 1] - 2 * q[i] + q[i - 1] for i in range(1, len(q) - 1)]
                c = c[1:len(q) - 1]
            else:
                response = q
            lag, r = best_lag(c, response, max_lag)
            lags.append(lag)
            lines.append("  %s: the command best explains the %s %d period(s) later (correlation %.2f)"
                         % (j, "acceleration" if mode == "effort" else "position", lag, r))
        if lags:
            lines.append("latency: %d to %d joint-state periods (%.1f to %.1f ms): randomise action_latency around it"
                         % (min(lags), max(lags), 1e3 * period * min(lags), 1e3 * period * max(lags)))
    return "\n".join(lines)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("bag")
    p.add_argument("--joint-states", default="/joint_states")
    p.add_argument("--command", help="the commands' topic (std_msgs/Float64MultiArray)")
    p.add_argument("--joints", help="comma-separated joints, in the command's order (default: the joint states' names)")
    p.add_argument("--mode", choices=["effort", "position"], default="effort")
    p.add_argument("--max-lag", type=int, default=10)
    a = p.parse_args(argv)
    states, commands = read_bag(a.bag, a.joint_states, a.command)
    print(report(states, commands, a.joints.split(",") if a.joints else None, a.mode, a.max_lag))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
