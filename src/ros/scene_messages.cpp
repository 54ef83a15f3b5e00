#include "opac/ros/scene_messages.hpp"

#include <cstddef>
#include <utility>

namespace opac {
namespace scene {
namespace {

std::string object_name(const mjModel* m, mjtObj type, int id, const char* kind) {
  const char* name = mj_id2name(m, type, id);
  return name != nullptr && *name != '\0' ? std::string(name) : std::string(kind) + std::to_string(id);
}

// p + R(q) v, q w-first.
geometry_msgs::Point offset_point(const mjtNum* p, const mjtNum* q, double vx, double vy, double vz) {
  mjtNum v[3] = {vx, vy, vz};
  mjtNum rotated[3];
  mju_rotVecQuat(rotated, v, q);
  geometry_msgs::Point out;
  out.x = p[0] + rotated[0];
  out.y = p[1] + rotated[1];
  out.z = p[2] + rotated[2];
  return out;
}

std_msgs::ColorRGBA geom_colour(const mjModel* m, int geom) {
  const float* rgba = m->geom_rgba + 4 * geom;
  const int mat = m->geom_matid[geom];
  const bool default_rgba = rgba[0] == 0.5f && rgba[1] == 0.5f && rgba[2] == 0.5f && rgba[3] == 1.0f;
  if (mat >= 0 && default_rgba) rgba = m->mat_rgba + 4 * mat;
  std_msgs::ColorRGBA c;
  c.r = rgba[0];
  c.g = rgba[1];
  c.b = rgba[2];
  c.a = rgba[3];
  return c;
}

}  // namespace

geometry_msgs::Quaternion quaternion_from_mujoco(const mjtNum* wxyz) {
  geometry_msgs::Quaternion q;
  q.w = wxyz[0];
  q.x = wxyz[1];
  q.y = wxyz[2];
  q.z = wxyz[3];
  return q;
}

void quaternion_to_mujoco(const geometry_msgs::Quaternion& q, mjtNum* wxyz) {
  wxyz[0] = q.w;
  wxyz[1] = q.x;
  wxyz[2] = q.y;
  wxyz[3] = q.z;
}

std::string body_name(const mjModel* m, int body) { return object_name(m, mjOBJ_BODY, body, "body"); }
std::string joint_name(const mjModel* m, int joint) { return object_name(m, mjOBJ_JOINT, joint, "joint"); }

std::string body_frame(const mjModel* m, int body, const std::string& prefix, const std::string& world_frame) {
  return body == 0 ? world_frame : prefix + body_name(m, body);
}

// ---- joint states ----------------------------------------------------------

std::vector<int> state_joint_ids(const mjModel* m) {
  std::vector<int> ids;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] == mjJNT_HINGE || m->jnt_type[j] == mjJNT_SLIDE) ids.push_back(j);
  }
  return ids;
}

void init_joint_state(const mjModel* m, sensor_msgs::JointState& msg) {
  const std::vector<int> ids = state_joint_ids(m);
  msg.name.clear();
  for (int j : ids) msg.name.push_back(joint_name(m, j));
  msg.position.assign(ids.size(), 0.0);
  msg.velocity.assign(ids.size(), 0.0);
  msg.effort.assign(ids.size(), 0.0);
}

void fill_joint_state(const mjModel* m, const mjData* d, const ros::Time& stamp, sensor_msgs::JointState& msg) {
  msg.header.stamp = stamp;
  std::size_t k = 0;
  for (int j = 0; j < m->njnt && k < msg.position.size(); ++j) {
    if (m->jnt_type[j] != mjJNT_HINGE && m->jnt_type[j] != mjJNT_SLIDE) continue;
    const int dof = m->jnt_dofadr[j];
    msg.position[k] = d->qpos[m->jnt_qposadr[j]];
    msg.velocity[k] = d->qvel[dof];
    msg.effort[k] = d->qfrc_actuator[dof];
    ++k;
  }
}

sensor_msgs::JointState make_joint_state(const mjModel* m, const mjData* d, const ros::Time& stamp) {
  sensor_msgs::JointState msg;
  init_joint_state(m, msg);
  fill_joint_state(m, d, stamp, msg);
  return msg;
}

// ---- body transforms -------------------------------------------------------

void init_body_transforms(const mjModel* m, const std::string& prefix, const std::string& world_frame,
                          std::vector<geometry_msgs::TransformStamped>& transforms, int view_body) {
  transforms.assign(m->nbody > 0 ? m->nbody - 1 : 0, geometry_msgs::TransformStamped());
  for (int b = 1; b < m->nbody; ++b) {
    geometry_msgs::TransformStamped& t = transforms[b - 1];
    t.header.frame_id = world_frame;
    t.child_frame_id = body_frame(m, b, prefix, world_frame);
    t.transform.rotation.w = 1.0;
  }
  if (view_body >= 1 && view_body < m->nbody) {
    geometry_msgs::TransformStamped view;
    view.header.frame_id = body_frame(m, view_body, prefix, world_frame);
    view.child_frame_id = prefix + kViewFrame;
    view.transform.rotation.w = 1.0;
    transforms.push_back(view);
  }
}

void fill_body_transforms(const mjModel* m, const mjData* d, const ros::Time& stamp,
                          std::vector<geometry_msgs::TransformStamped>& transforms) {
  for (int b = 1; b < m->nbody && static_cast<std::size_t>(b - 1) < transforms.size(); ++b) {
    geometry_msgs::TransformStamped& t = transforms[b - 1];
    t.header.stamp = stamp;
    const mjtNum* p = d->xpos + 3 * b;
    t.transform.translation.x = p[0];
    t.transform.translation.y = p[1];
    t.transform.translation.z = p[2];
    t.transform.rotation = quaternion_from_mujoco(d->xquat + 4 * b);
  }
  // The view frame, after the bodies: fixed to its body, restamped.
  for (size_t k = static_cast<size_t>(m->nbody > 0 ? m->nbody - 1 : 0); k < transforms.size(); ++k) {
    transforms[k].header.stamp = stamp;
  }
}

tf2_msgs::TFMessage make_body_transforms(const mjModel* m, const mjData* d, const ros::Time& stamp,
                                         const std::string& prefix, const std::string& world_frame, int view_body) {
  tf2_msgs::TFMessage msg;
  init_body_transforms(m, prefix, world_frame, msg.transforms, view_body);
  fill_body_transforms(m, d, stamp, msg.transforms);
  return msg;
}

// ---- geom markers ----------------------------------------------------------

std::vector<visualization_msgs::Marker> geom_markers(const mjModel* m, int geom, const std::string& prefix,
                                                     const std::string& world_frame) {
  const mjtNum* size = m->geom_size + 3 * geom;
  const mjtNum* pos = m->geom_pos + 3 * geom;
  const mjtNum* quat = m->geom_quat + 4 * geom;

  visualization_msgs::Marker base;
  base.header.frame_id = body_frame(m, m->geom_bodyid[geom], prefix, world_frame);
  base.ns = kGeomNamespace;
  base.action = visualization_msgs::Marker::ADD;
  base.frame_locked = true;
  base.color = geom_colour(m, geom);
  base.pose.position.x = pos[0];
  base.pose.position.y = pos[1];
  base.pose.position.z = pos[2];
  base.pose.orientation = quaternion_from_mujoco(quat);

  std::vector<visualization_msgs::Marker> out;
  switch (m->geom_type[geom]) {
    case mjGEOM_SPHERE: {
      base.type = visualization_msgs::Marker::SPHERE;
      base.scale.x = base.scale.y = base.scale.z = 2 * size[0];
      out.push_back(base);
      break;
    }
    case mjGEOM_ELLIPSOID: {
      base.type = visualization_msgs::Marker::SPHERE;
      base.scale.x = 2 * size[0];
      base.scale.y = 2 * size[1];
      base.scale.z = 2 * size[2];
      out.push_back(base);
      break;
    }
    case mjGEOM_BOX: {
      base.type = visualization_msgs::Marker::CUBE;
      base.scale.x = 2 * size[0];
      base.scale.y = 2 * size[1];
      base.scale.z = 2 * size[2];
      out.push_back(base);
      break;
    }
    case mjGEOM_CYLINDER: {  // size: radius, half-length; axis: local z
      base.type = visualization_msgs::Marker::CYLINDER;
      base.scale.x = base.scale.y = 2 * size[0];
      base.scale.z = 2 * size[1];
      out.push_back(base);
      break;
    }
    case mjGEOM_PLANE: {  // size: half-extents in x and y (0: infinite); normal: local z
      base.type = visualization_msgs::Marker::CUBE;
      base.scale.x = 2 * (size[0] > 0 ? size[0] : kInfinitePlaneHalfExtent);
      base.scale.y = 2 * (size[1] > 0 ? size[1] : kInfinitePlaneHalfExtent);
      base.scale.z = kPlaneThickness;
      base.pose.position = offset_point(pos, quat, 0, 0, -0.5 * kPlaneThickness);
      out.push_back(base);
      break;
    }
    case mjGEOM_CAPSULE: {  // size: radius, half-length of the cylinder part; axis: local z
      const double r = size[0];
      const double h = size[1];
      visualization_msgs::Marker shaft = base;
      shaft.type = visualization_msgs::Marker::CYLINDER;
      shaft.scale.x = shaft.scale.y = 2 * r;
      shaft.scale.z = 2 * h;
      out.push_back(shaft);
      for (double end : {h, -h}) {
        visualization_msgs::Marker cap = base;
        cap.type = visualization_msgs::Marker::SPHERE;
        cap.scale.x = cap.scale.y = cap.scale.z = 2 * r;
        cap.pose.position = offset_point(pos, quat, 0, 0, end);
        out.push_back(cap);
      }
      break;
    }
    default:  // mesh, height field, SDF: not drawn
      break;
  }
  return out;
}

visualization_msgs::MarkerArray make_geom_markers(const mjModel* m, const std::string& prefix,
                                                  const std::string& world_frame, const ros::Time& stamp) {
  visualization_msgs::MarkerArray array;
  int id = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    for (visualization_msgs::Marker& marker : geom_markers(m, g, prefix, world_frame)) {
      marker.id = id++;
      marker.header.stamp = stamp;
      array.markers.push_back(std::move(marker));
    }
  }
  return array;
}

void stamp_markers(const ros::Time& stamp, visualization_msgs::MarkerArray& markers) {
  for (visualization_msgs::Marker& marker : markers.markers) marker.header.stamp = stamp;
}

}  // namespace scene
}  // namespace opac
