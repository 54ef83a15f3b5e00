// Pure conversions from a MuJoCo model and state (mjModel / mjData, as a
// MujocoTask holds them) to the ROS messages a mujoco_sim node publishes:
//
//   sensor_msgs/JointState          the model's hinge and slide joints (free
//                                   and ball joints are left to tf): name,
//                                   position (qpos), velocity (qvel), effort
//                                   (qfrc_actuator, the actuator force on the
//                                   joint's degree of freedom).
//   geometry_msgs/TransformStamped  one per body except the world body:
//                                   world_frame -> prefix + body name, from
//                                   xpos and xquat (MuJoCo quaternions are
//                                   w-first; ROS's are x, y, z, w).
//   visualization_msgs/MarkerArray  every geom, frame-locked to its body's
//                                   frame (world geoms to world_frame) with the
//                                   geom's local pose (geom_pos, geom_quat),
//                                   namespace "geoms"; see geom_markers().
//
// No node handles, no publishing, no clock: the functions fill messages and
// can be unit-tested on a hand-built model. The init_* functions allocate
// (names, array sizes) and are meant to run once; the fill_* functions only
// overwrite values in messages that init_* prepared, so a node can reuse the
// messages step after step without allocating.
#pragma once

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Quaternion.h>
#include <geometry_msgs/TransformStamped.h>
#include <mujoco/mujoco.h>
#include <ros/time.h>
#include <sensor_msgs/JointState.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>
#include <vector>

namespace opac {
namespace scene {

// The marker namespace of the geoms.
constexpr const char* kGeomNamespace = "geoms";

// Half-extent (m) of a plane drawn for an infinite MuJoCo plane (size 0), and
// the thickness (m) of the thin box that draws a plane; the box's top face
// is the plane.
constexpr double kInfinitePlaneHalfExtent = 50.0;
constexpr double kPlaneThickness = 0.002;

// MuJoCo (w, x, y, z) -> ROS (x, y, z, w), and back.
geometry_msgs::Quaternion quaternion_from_mujoco(const mjtNum* wxyz);
void quaternion_to_mujoco(const geometry_msgs::Quaternion& q, mjtNum* wxyz);

// The name of an object, or "<kind><id>" when the model leaves it unnamed.
std::string body_name(const mjModel* m, int body);
std::string joint_name(const mjModel* m, int joint);

// The tf frame of a body: world_frame for the world body (0), else
// prefix + body name.
std::string body_frame(const mjModel* m, int body, const std::string& prefix, const std::string& world_frame);

// ---- joint states ----------------------------------------------------------

// The ids of the hinge and slide joints, in model order.
std::vector<int> state_joint_ids(const mjModel* m);

// Names and array sizes (header.frame_id left empty).
void init_joint_state(const mjModel* m, sensor_msgs::JointState& msg);
// Positions, velocities, efforts and stamp; msg must come from init_joint_state.
void fill_joint_state(const mjModel* m, const mjData* d, const ros::Time& stamp, sensor_msgs::JointState& msg);
sensor_msgs::JointState make_joint_state(const mjModel* m, const mjData* d, const ros::Time& stamp);

// ---- body transforms -------------------------------------------------------

// The frame a viewer follows: prefix + kViewFrame, the spec's base body with
// another name, so that one rviz configuration follows any robot.
constexpr const char* kViewFrame = "opac_view";

// One transform per body 1..nbody-1, in body order: parent world_frame, child
// prefix + body name; then, for a view_body >= 1, prefix + kViewFrame at that
// body's frame (an identity transform from it).
void init_body_transforms(const mjModel* m, const std::string& prefix, const std::string& world_frame,
                          std::vector<geometry_msgs::TransformStamped>& transforms, int view_body = -1);
// Translations (xpos), rotations (xquat) and stamps (the view frame's too).
void fill_body_transforms(const mjModel* m, const mjData* d, const ros::Time& stamp,
                          std::vector<geometry_msgs::TransformStamped>& transforms);
tf2_msgs::TFMessage make_body_transforms(const mjModel* m, const mjData* d, const ros::Time& stamp,
                                         const std::string& prefix, const std::string& world_frame,
                                         int view_body = -1);

// ---- geom markers ----------------------------------------------------------

// The markers of one geom in its body's frame (header.stamp left 0, ids left
// 0): sphere -> SPHERE; box -> CUBE; cylinder -> CYLINDER; ellipsoid ->
// scaled SPHERE; plane -> a thin CUBE whose top face is the plane (an infinite
// plane, size 0, drawn kInfinitePlaneHalfExtent wide); capsule -> a CYLINDER
// of the capsule's length plus two SPHEREs at its ends. Meshes, height fields
// and other types give no marker. The colour is geom_rgba, or the material's
// rgba when the geom has a material and leaves its rgba at MuJoCo's default
// (0.5 0.5 0.5 1), as MuJoCo's own renderer does.
std::vector<visualization_msgs::Marker> geom_markers(const mjModel* m, int geom, const std::string& prefix,
                                                     const std::string& world_frame);

// The markers of every geom, namespace "geoms", ids 0, 1, 2, ... in geom
// order, frame_locked, action ADD, stamp `stamp`.
visualization_msgs::MarkerArray make_geom_markers(const mjModel* m, const std::string& prefix,
                                                  const std::string& world_frame, const ros::Time& stamp);
// Sets the stamp of every marker (for republishing the same array).
void stamp_markers(const ros::Time& stamp, visualization_msgs::MarkerArray& markers);

}  // namespace scene
}  // namespace opac
