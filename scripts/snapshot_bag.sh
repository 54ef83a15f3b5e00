#!/usr/bin/env bash
# snapshot_bag.sh BAG OUT.png [SECONDS]
#
# Plays a bag (as launch/record.launch writes them: /tf, /clock, markers, ...)
# into rviz with config/opac.rviz on a virtual X display (Xvfb), and saves a
# screenshot of the rviz window after SECONDS (default 4) of playback. It
# starts its own roscore on a free port and its own X display, so it touches
# no running ROS graph, and stops every process it started when it ends,
# whether it succeeded or not.
#
# Time: rviz runs on /use_sim_time. A bag that holds /clock (a sim's
# simulated time, which the /tf and marker stamps follow) is played with that
# clock; a bag without one is played with `rosbag play --clock`.
#
# Environment (optional):
#   RVIZ_CONFIG       rviz config (default: config/opac.rviz of this checkout)
#   SNAPSHOT_SIZE     screen size WxH (default 1200x800, the config's window)
#   SNAPSHOT_TIMEOUT  seconds to wait for roscore, Xvfb and rviz (default 60)
#   SNAPSHOT_KEEP_LOGS=1  keep the temporary folder with every process's log
#
# Needs Debian's rviz, xvfb, x11-utils (xwininfo) and imagemagick (import):
#   apt-get install -y --no-install-recommends rviz xvfb x11-utils imagemagick
set -u

usage() { echo "usage: $0 BAG OUT.png [SECONDS]" >&2; exit 2; }
[ $# -ge 2 ] && [ $# -le 3 ] || usage
BAG=$1
OUT=$2
DELAY=${3:-4}
case $DELAY in ''|*[!0-9.]*) echo "snapshot_bag: SECONDS must be a number, not '$DELAY'" >&2; exit 2 ;; esac

export PATH=/usr/bin:/bin:$PATH
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CONFIG=${RVIZ_CONFIG:-$HERE/../config/opac.rviz}
SIZE=${SNAPSHOT_SIZE:-1200x800}
TIMEOUT=${SNAPSHOT_TIMEOUT:-60}

die() { echo "snapshot_bag: $*" >&2; exit 1; }
[ -f "$BAG" ] || die "no bag at $BAG"
[ -f "$CONFIG" ] || die "no rviz config at $CONFIG"
for tool in roscore rosbag rviz Xvfb xwininfo import python3 setsid; do
  command -v "$tool" >/dev/null 2>&1 || die "$tool is missing (apt-get install -y --no-install-recommends rviz xvfb x11-utils imagemagick)"
done
BAG=$(readlink -f "$BAG")
OUT_DIR=$(dirname "$OUT")
[ -d "$OUT_DIR" ] || die "no folder $OUT_DIR for $OUT"

# The bag's topics, and whether it has its own /clock.
TOPICS=$(python3 - "$BAG" <<'EOF'
import sys, rosbag
with rosbag.Bag(sys.argv[1]) as b:
    print(" ".join(sorted(b.get_type_and_topic_info().topics)))
EOF
) || die "cannot read $BAG"

TMP=$(mktemp -d /tmp/snapshot_bag.XXXXXX) || die "cannot make a temporary folder"
PIDS=()   # every process started here leads its own process group (setsid)
FAILED=1

# session_alive PID: a process of the session PID leads (setsid) is still
# running (zombies, which exited and wait for their parent, do not count).
session_alive() { ps -o stat= --sid "$1" 2>/dev/null | grep -qv '^Z'; }

# stop INDEX: SIGINT to the process group of PIDS[INDEX], then SIGTERM and
# SIGKILL if it has not gone after 5 s and 1 s.
stop() {
  local pid=${PIDS[$1]} signal tries
  for signal in INT TERM KILL; do
    session_alive "$pid" || break
    kill -"$signal" -- "-$pid" 2>/dev/null
    case $signal in INT) tries=50 ;; *) tries=10 ;; esac
    for ((; tries > 0; tries--)); do session_alive "$pid" || break; sleep 0.1; done
  done
  wait "$pid" 2>/dev/null
}

cleanup() {
  local i
  # Newest first (rosbag play, rviz, Xvfb, roscore), one after the other, so
  # that rviz leaves before its X server and every node before the master.
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do stop "$i"; done
  if [ "$FAILED" = 1 ] || [ "${SNAPSHOT_KEEP_LOGS:-0}" = 1 ]; then
    echo "snapshot_bag: logs kept in $TMP" >&2
  else
    rm -rf "$TMP"
  fi
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# start NAME CMD...: runs CMD in its own session (so its whole process group
# can be stopped), output to $TMP/NAME.log, stdin from /dev/null.
start() {
  local name=$1; shift
  setsid "$@" </dev/null >"$TMP/$name.log" 2>&1 &
  PIDS+=($!)
}
# alive INDEX: PIDS[INDEX] runs (an exited child stays a zombie until waited for).
alive() {
  local state
  state=$(ps -o stat= -p "${PIDS[$1]}" 2>/dev/null) || return 1
  case $state in Z*) return 1 ;; esac
}
# wait_until SECONDS INDEX CMD...: polls CMD every 0.2 s while the process
# PIDS[INDEX] lives.
wait_until() {
  local end=$((SECONDS + $1)) index=$2; shift 2
  until "$@" >/dev/null 2>&1; do
    alive "$index" || return 1
    [ $SECONDS -ge $end ] && return 1
    sleep 0.2
  done
}

# ---- roscore on a free port, logs and ROS_HOME in $TMP ----------------------
PORT=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])') ||
  die "cannot find a free port"
export ROS_MASTER_URI=http://127.0.0.1:$PORT ROS_HOSTNAME=127.0.0.1 ROS_HOME=$TMP/ros_home ROS_LOG_DIR=$TMP/ros_log
unset ROS_IP ROS_NAMESPACE
start roscore roscore -p "$PORT"
ROSCORE=$((${#PIDS[@]} - 1))
master_up() { rosparam get /run_id; }
wait_until "$TIMEOUT" "$ROSCORE" master_up || { cat "$TMP/roscore.log" >&2; die "roscore did not come up on port $PORT"; }
rosparam set /use_sim_time true || die "cannot set /use_sim_time"

# ---- Xvfb on a free display ---------------------------------------------------
exec 3>"$TMP/display"
setsid Xvfb -displayfd 3 -screen 0 "${SIZE}x24" -nolisten tcp -noreset </dev/null >"$TMP/xvfb.log" 2>&1 &
PIDS+=($!)
exec 3>&-
XVFB=$((${#PIDS[@]} - 1))
display_ready() { [ -s "$TMP/display" ]; }
wait_until "$TIMEOUT" "$XVFB" display_ready || { cat "$TMP/xvfb.log" >&2; die "Xvfb did not start"; }
export DISPLAY=:$(head -n1 "$TMP/display")

# ---- rviz, ready when its window is up and it subscribes to the bag's topics --
start rviz rviz -d "$CONFIG"
RVIZ=$((${#PIDS[@]} - 1))
# rviz subscribes to /tf and to every marker topic of its config.
MARKER_TOPICS=$(sed -n 's/^ *Marker Topic: *//p' "$CONFIG" | tr '\n' ' ')
rviz_subscribed() {
  python3 - "$ROS_MASTER_URI" /tf $MARKER_TOPICS <<'EOF'
import sys, xmlrpc.client
code, _, (pubs, subs, srvs) = xmlrpc.client.ServerProxy(sys.argv[1]).getSystemState("/snapshot_bag")
subscribers = {topic: nodes for topic, nodes in subs}
# rviz's node name is anonymous: /rviz_<time>.
sys.exit(0 if all(any(n.startswith("/rviz") for n in subscribers.get(t, [])) for t in sys.argv[2:]) else 1)
EOF
}
rviz_window() { xwininfo -root -tree 2>/dev/null | grep -i 'rviz' | grep -v 'has no name' | awk '{print $1}' | head -n1; }
rviz_shown() { [ -n "$(rviz_window)" ]; }
wait_until "$TIMEOUT" "$RVIZ" rviz_subscribed || { tail -n 30 "$TMP/rviz.log" >&2; die "rviz did not subscribe to /tf and $MARKER_TOPICS"; }
wait_until "$TIMEOUT" "$RVIZ" rviz_shown || { tail -n 30 "$TMP/rviz.log" >&2; die "no rviz window on $DISPLAY"; }
sleep 2  # the first frames (Ogre's set-up under software GL)

# ---- play -------------------------------------------------------------------------
case " $TOPICS " in
  *" /clock "*) CLOCK_ARGS=() ;;   # the bag's own simulated clock
  *) CLOCK_ARGS=(--clock) ;;
esac
start play rosbag play "${CLOCK_ARGS[@]}" "$BAG"
PLAY=$((${#PIDS[@]} - 1))
sleep "$DELAY"
alive "$RVIZ" || { tail -n 30 "$TMP/rviz.log" >&2; die "rviz died during playback"; }
if ! alive "$PLAY"; then
  echo "snapshot_bag: the bag ended before $DELAY s of playback; the picture shows its last state" >&2
fi

# ---- screenshot of the rviz window -----------------------------------------------
WIN=$(rviz_window)
if [ -n "$WIN" ]; then
  import -display "$DISPLAY" -window "$WIN" "$OUT" || die "import failed"
else
  import -display "$DISPLAY" -window root "$OUT" || die "import failed"
fi
[ -s "$OUT" ] || die "no screenshot written"
FAILED=0
echo "snapshot_bag: wrote $OUT ($(identify -format '%wx%h' "$OUT" 2>/dev/null)) after $DELAY s of $BAG"
