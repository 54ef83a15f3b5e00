"""opac_cli: the opac_agent node from a shell (rosrun opac opac_cli ...).

    opac_cli status              the latest status, for people
    opac_cli watch               the progress line, redrawn (Ctrl-C ends)
    opac_cli train N             train N more steps (0: to total_steps)
    opac_cli pause               stop training after the current step
    opac_cli evaluate N          N evaluation episodes of the current policy
    opac_cli save [PATH]         write a checkpoint ("" = the run's default)
    opac_cli load PATH           load a checkpoint (pause first)

Exit status: 0 done, 1 the agent refused (its message on stderr), 2 bad
usage, 3 no agent (or no ROS master) answered.
"""
import argparse
import math
import sys

import rospy

from opac.agent_client import AgentClient
from opac.errors import AgentError, NodeTimeoutError

EXIT_REFUSED = 1
EXIT_NO_ANSWER = 3


def format_duration(seconds):
    if not math.isfinite(seconds) or seconds < 0:
        return "?"
    s = int(seconds + 0.5)
    if s >= 3600:
        return "%dh%02dm" % (s // 3600, (s // 60) % 60)
    if s >= 60:
        return "%dm%02ds" % (s // 60, s % 60)
    return "%ds" % s


def progress_line(s):
    """One line: state, step, rates, ETA, last episode and evaluation."""
    parts = ["%s" % s.state, "step %d/%d (%.1f%%)" % (s.step, s.total_steps, s.percent),
             "%.0f steps/s" % s.env_steps_per_s, "%.0f updates/s" % s.updates_per_s,
             "ETA %s" % (format_duration(s.eta_s) if s.training else "-"),
             "last episode %.1f" % s.last_episode_return]
    if s.last_evaluation_step > 0:
        parts.append("last eval %.1f +- %.1f @ %d" % (s.last_evaluation_mean, s.last_evaluation_std,
                                                      s.last_evaluation_step))
    return " | ".join(parts)


def status_text(namespace, s):
    """The status as a few lines for people."""
    lines = ["%s: %s %s, %s" % (namespace, s.task, s.preset, s.state),
             "  step %d of %d (%.1f%%), %.0f steps/s, %.0f updates/s, ETA %s"
             % (s.step, s.total_steps, s.percent, s.env_steps_per_s, s.updates_per_s,
                format_duration(s.eta_s) if s.training else "-"),
             "  episodes %d, last return %.1f (%d steps)" % (s.episode, s.last_episode_return, s.last_episode_length)]
    if s.last_evaluation_step > 0:
        lines.append("  last evaluation @ %d: %.1f +- %.1f" % (s.last_evaluation_step, s.last_evaluation_mean,
                                                              s.last_evaluation_std))
    else:
        lines.append("  no evaluation yet")
    if s.best_evaluation_step > 0:
        lines.append("  best evaluation @ %d: %.1f%s" % (s.best_evaluation_step, s.best_evaluation_mean,
                                                        (" (the policy to deploy: %s)" % s.best_checkpoint)
                                                        if s.best_checkpoint else ""))
    if s.last_value_step > 0:
        lines.append("  value bias @ %d: %+.1f (Q %.1f, return %.1f, critic spread %.1f)"
                     % (s.last_value_step, s.last_value_bias, s.last_value_estimate, s.last_value_return,
                        s.last_value_critic_std))
    lines.append("  updates %d, alpha %.4g, critic loss %.4g, actor loss %.4g"
                 % (s.updates, s.alpha, s.critic_loss, s.actor_loss))
    return "\n".join(lines)


def evaluation_text(e):
    return "\n".join(["returns: " + " ".join("%.1f" % r for r in e.returns),
                      "lengths: " + " ".join("%d" % n for n in e.lengths),
                      "mean %.1f +- %.1f over %d episodes" % (e.mean, e.std, len(e.returns))])


def watch(agent, until_stopped, out):
    """Redraws the progress line on a terminal (a line per status otherwise) until Ctrl-C,
    or with until_stopped until a status says the run is not training."""
    redraw = out.isatty()
    since = rospy.Time.now()
    last = None
    try:
        while True:
            s = agent.wait_for_status(lambda m: last is None or m.header.stamp > last, since=since, timeout=None)
            last = s.header.stamp
            if redraw:
                out.write("\r\033[K" + progress_line(s))
            else:
                out.write(progress_line(s) + "\n")
            out.flush()
            if until_stopped and s.state != "training":
                break
    except KeyboardInterrupt:
        pass
    if redraw:
        out.write("\n")


def count(low):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError("%r is not an integer" % text) from None
        if value < low:
            raise argparse.ArgumentTypeError("%d is below %d" % (value, low))
        return value
    return parse


def parser():
    p = argparse.ArgumentParser(prog="opac_cli", description="Drive an opac_agent node from a shell.",
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="exit status: 0 done, 1 refused by the agent, 2 bad usage, 3 no answer")
    p.add_argument("--ns", default="/opac", help="the agent's service namespace (default /opac)")
    p.add_argument("--timeout", type=float, default=10.0,
                   help="seconds to wait for the agent to answer (default 10)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sub.add_parser("status", help="print the latest status")
    w = sub.add_parser("watch", help="show the progress line until Ctrl-C")
    w.add_argument("--until-stopped", action="store_true", help="end when the run is not training")
    t = sub.add_parser("train", help="train N more steps (0: up to total_steps)")
    t.add_argument("steps", type=count(0), metavar="N")
    sub.add_parser("pause", help="stop training after the current step")
    e = sub.add_parser("evaluate", help="run N evaluation episodes of the current policy")
    e.add_argument("episodes", type=count(1), metavar="N")
    s = sub.add_parser("save", help="write a checkpoint")
    s.add_argument("path", nargs="?", default="", metavar="PATH", help="default: the run's checkpoint.bin")
    s.add_argument("--replay-buffer", action="store_true", help="include the replay buffer")
    ld = sub.add_parser("load", help="load a checkpoint (pause first)")
    ld.add_argument("path", metavar="PATH")
    return p


def run(args, out):
    agent = AgentClient(args.ns, timeout=args.timeout)
    if args.command == "status":
        out.write(status_text(agent.namespace, agent.status()) + "\n")
    elif args.command == "watch":
        watch(agent, args.until_stopped, out)
    elif args.command == "train":
        out.write(agent.train(args.steps) + "\n")
    elif args.command == "pause":
        out.write(agent.pause() + "\n")
    elif args.command == "evaluate":
        out.write(evaluation_text(agent.evaluate(args.episodes)) + "\n")
    elif args.command == "save":
        out.write("saved %s\n" % agent.save(args.path, args.replay_buffer))
    elif args.command == "load":
        out.write(agent.load(args.path) + "\n")


def main(argv=None):
    p = parser()
    args = p.parse_args(rospy.myargv(sys.argv if argv is None else argv)[1:])
    if not args.timeout > 0:
        p.error("--timeout must be positive")
    if args.command == "load" and not args.path:
        p.error("load needs a PATH")
    try:
        run(args, sys.stdout)
    except AgentError as e:
        sys.stderr.write("opac_cli: refused by %s: %s\n" % (e.service, e))
        return EXIT_REFUSED
    except NodeTimeoutError as e:
        sys.stderr.write("opac_cli: %s\n" % e)
        return EXIT_NO_ANSWER
    return 0
