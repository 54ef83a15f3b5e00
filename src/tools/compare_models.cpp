// opac_compare_models: checks one of our MJCF models against a reference MJCF
// model (Gym's -v2 files, given by path: see scripts/compare_models.sh).
//
//   opac_compare_models OURS.xml REFERENCE.xml [--steps N] [--frame-skip K] [--seed S]
//
// 1. Static figures: sizes, physics options, qpos0 and the joint order, every
//    body (mass, principal inertia, parent, centre of mass in the world at
//    qpos0; matched by name), every joint (type, range, armature, damping,
//    stiffness, ...; by name), every geom (friction, contact settings, size,
//    world placement at qpos0; by name), every actuator (gear, ctrlrange, the
//    joint it drives; by index) and every tendon (by name). World-frame
//    figures are taken at qpos0, so a model may lay out its body frames
//    differently (local instead of global coordinates) and still match.
// 2. Dynamics: both models start from mj_resetData and receive the same
//    seeded pseudo-random controls (uniform in each actuator's ctrlrange,
//    each held for K mj_steps); the qpos/qvel differences are printed at
//    control steps 1, 10, 100 and N.
//
// Reals match when |a - b| <= 1e-6 max(|a|, |b|) (or |a - b| <= 1e-10 near
// zero); integers and kinds must be equal. The trajectories match when
// max |qpos_ours - qpos_ref| over control steps 1..100 is below 1e-6.
//
// Exit code: 0 everything matches (PASS), 1 a mismatch (FAIL), 2 bad usage or
// a model that does not load.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "opac/sim/mujoco_ptr.hpp"

namespace {

constexpr double kRelativeTolerance = 1e-6;
constexpr double kAbsoluteTolerance = 1e-10;
constexpr double kTrajectoryTolerance = 1e-6;
constexpr int kTrajectoryCheckStep = 100;

constexpr int kExitPass = 0;
constexpr int kExitFail = 1;
constexpr int kExitError = 2;

constexpr const char* kUsage =
    "usage: opac_compare_models OURS.xml REFERENCE.xml [--steps N] [--frame-skip K] [--seed S]\n"
    "  --steps N       control steps to simulate (default 1000, at least 1)\n"
    "  --frame-skip K  mj_step calls per control step (default 1)\n"
    "  --seed S        seed of the control sequence (default 1)\n";

// ---------------------------------------------------------------------------
// Command line
// ---------------------------------------------------------------------------

struct Options {
  std::string ours_path;
  std::string ref_path;
  long steps = 1000;
  long frame_skip = 1;
  uint64_t seed = 1;
};

bool parse_unsigned(const std::string& text, uint64_t& value) {
  if (text.empty() || text[0] == '-') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long parsed = std::strtoull(text.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return false;
  value = parsed;
  return true;
}

bool parse_count(const std::string& text, long& value) {
  uint64_t parsed = 0;
  if (!parse_unsigned(text, parsed) || parsed < 1 || parsed > 100000000ULL) return false;
  value = static_cast<long>(parsed);
  return true;
}

std::optional<Options> parse_options(int argc, char** argv) {
  Options options;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(kExitPass);
    }
    if (arg.rfind("--", 0) != 0) {
      positional.push_back(arg);
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "error: %s needs a value\n%s", arg.c_str(), kUsage);
      return std::nullopt;
    }
    const std::string value = argv[++i];
    bool ok = false;
    if (arg == "--steps") {
      ok = parse_count(value, options.steps);
    } else if (arg == "--frame-skip") {
      ok = parse_count(value, options.frame_skip);
    } else if (arg == "--seed") {
      ok = parse_unsigned(value, options.seed);
    } else {
      std::fprintf(stderr, "error: unknown option %s\n%s", arg.c_str(), kUsage);
      return std::nullopt;
    }
    if (!ok) {
      std::fprintf(stderr, "error: bad value '%s' for %s\n%s", value.c_str(), arg.c_str(), kUsage);
      return std::nullopt;
    }
  }
  if (positional.size() != 2) {
    std::fprintf(stderr, "error: expected two model files, got %zu\n%s", positional.size(), kUsage);
    return std::nullopt;
  }
  options.ours_path = positional[0];
  options.ref_path = positional[1];
  return options;
}

// ---------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------

using ModelPtr = opac::MjModelPtr;
using DataPtr = opac::MjDataPtr;

// A model with its data in the initial state (mj_resetData + mj_forward), so
// that world-frame figures at qpos0 are at hand.
struct Loaded {
  ModelPtr model;
  DataPtr data;
};

void print_mujoco_warning(const char* message) { std::fprintf(stderr, "mujoco warning: %s\n", message); }

[[noreturn]] void exit_on_mujoco_error(const char* message) {
  std::fprintf(stderr, "mujoco error: %s\n", message);
  std::exit(kExitError);
}

// MuJoCo's default handlers also write MUJOCO_LOG.TXT into the working
// directory; ours only print.
void install_mujoco_handlers() {
  mju_user_warning = print_mujoco_warning;
  mju_user_error = exit_on_mujoco_error;
}

std::optional<Loaded> load_model(const std::string& path, const char* role) {
  char error[1024] = "";
  mjModel* model = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (model == nullptr) {
    std::fprintf(stderr, "error: cannot load %s %s:\n  %s\n", role, path.c_str(),
                 error[0] != '\0' ? error : "(MuJoCo gave no message)");
    return std::nullopt;
  }
  if (error[0] != '\0') std::fprintf(stderr, "warning: loading %s %s: %s\n", role, path.c_str(), error);
  Loaded loaded{ModelPtr(model), DataPtr(mj_makeData(model))};
  mj_resetData(model, loaded.data.get());
  mj_forward(model, loaded.data.get());
  return loaded;
}

// ---------------------------------------------------------------------------
// Names
// ---------------------------------------------------------------------------

// An object's name, or "#<id>" when it has none (unnamed objects are then
// matched by their index).
std::string object_key(const mjModel* m, mjtObj type, int id) {
  if (id < 0) return "(none)";
  const char* name = mj_id2name(m, type, id);
  return (name != nullptr && name[0] != '\0') ? std::string(name) : "#" + std::to_string(id);
}

std::string integrator_name(int value) {
  switch (value) {
    case mjINT_EULER: return "Euler";
    case mjINT_RK4: return "RK4";
    case mjINT_IMPLICIT: return "implicit";
    default: return "integrator " + std::to_string(value);
  }
}

std::string solver_name(int value) {
  switch (value) {
    case mjSOL_PGS: return "PGS";
    case mjSOL_CG: return "CG";
    case mjSOL_NEWTON: return "Newton";
    default: return "solver " + std::to_string(value);
  }
}

std::string cone_name(int value) {
  switch (value) {
    case mjCONE_PYRAMIDAL: return "pyramidal";
    case mjCONE_ELLIPTIC: return "elliptic";
    default: return "cone " + std::to_string(value);
  }
}

std::string jacobian_name(int value) {
  switch (value) {
    case mjJAC_DENSE: return "dense";
    case mjJAC_SPARSE: return "sparse";
    case mjJAC_AUTO: return "auto";
    default: return "jacobian " + std::to_string(value);
  }
}

std::string joint_type_name(int value) {
  switch (value) {
    case mjJNT_FREE: return "free";
    case mjJNT_BALL: return "ball";
    case mjJNT_SLIDE: return "slide";
    case mjJNT_HINGE: return "hinge";
    default: return "joint type " + std::to_string(value);
  }
}

std::string geom_type_name(int value) {
  switch (value) {
    case mjGEOM_PLANE: return "plane";
    case mjGEOM_HFIELD: return "hfield";
    case mjGEOM_SPHERE: return "sphere";
    case mjGEOM_CAPSULE: return "capsule";
    case mjGEOM_ELLIPSOID: return "ellipsoid";
    case mjGEOM_CYLINDER: return "cylinder";
    case mjGEOM_BOX: return "box";
    case mjGEOM_MESH: return "mesh";
    default: return "geom type " + std::to_string(value);
  }
}

std::string transmission_name(int value) {
  switch (value) {
    case mjTRN_JOINT: return "joint";
    case mjTRN_JOINTINPARENT: return "jointinparent";
    case mjTRN_SLIDERCRANK: return "slidercrank";
    case mjTRN_TENDON: return "tendon";
    case mjTRN_SITE: return "site";
    default: return "transmission " + std::to_string(value);
  }
}

std::string warning_name(int value) {
  static const char* const names[mjNWARNING] = {"inertia", "contactfull", "cnstrfull", "vgeomfull",
                                                "badqpos", "badqvel",     "badqacc",   "badctrl"};
  return (value >= 0 && value < mjNWARNING) ? names[value] : "warning " + std::to_string(value);
}

// ---------------------------------------------------------------------------
// The tally of compared figures; one printed line per figure.
// ---------------------------------------------------------------------------

std::string format_real(double value) {
  char text[40];
  std::snprintf(text, sizeof(text), "%.10g", value);
  return text;
}

std::string format_reals(const std::vector<double>& values) {
  std::string text = "[";
  for (size_t i = 0; i < values.size(); ++i) text += (i ? " " : "") + format_real(values[i]);
  return text + "]";
}

bool reals_close(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return false;
  if (a == b) return true;  // also equal infinities
  const double difference = std::fabs(a - b);
  return difference <= kAbsoluteTolerance ||
         difference <= kRelativeTolerance * std::max(std::fabs(a), std::fabs(b));
}

class Tally {
 public:
  void section(const std::string& title) const { std::printf("\n== %s\n", title.c_str()); }

  void real(const std::string& label, double ours, double ref) {
    record(label, format_real(ours), format_real(ref), reals_close(ours, ref));
  }

  void reals(const std::string& label, const std::vector<double>& ours, const std::vector<double>& ref) {
    bool ok = ours.size() == ref.size();
    for (size_t i = 0; ok && i < ours.size(); ++i) ok = reals_close(ours[i], ref[i]);
    record(label, format_reals(ours), format_reals(ref), ok);
  }

  void integer(const std::string& label, long long ours, long long ref) {
    record(label, std::to_string(ours), std::to_string(ref), ours == ref);
  }

  void word(const std::string& label, const std::string& ours, const std::string& ref) {
    record(label, ours, ref, ours == ref);
  }

  void only_in(const std::string& label, bool in_ours) {
    record(label, in_ours ? "present" : "MISSING", in_ours ? "MISSING" : "present", false);
  }

  int checks() const { return checks_; }
  int mismatches() const { return mismatches_; }

 private:
  void record(const std::string& label, const std::string& ours, const std::string& ref, bool ok) {
    ++checks_;
    if (!ok) ++mismatches_;
    std::printf("  %-34s %-28s %-28s %s\n", label.c_str(), ours.c_str(), ref.c_str(), ok ? "ok" : "MISMATCH");
  }

  int checks_ = 0;
  int mismatches_ = 0;
};

std::vector<double> slice(const mjtNum* values, int n) { return std::vector<double>(values, values + n); }

// ---------------------------------------------------------------------------
// Matching objects by name
// ---------------------------------------------------------------------------

struct Pair {
  std::string key;
  int ours;
  int ref;
};

// The objects present in both models (in our order), after reporting those
// present in only one of them.
std::vector<Pair> match_by_name(const mjModel* ours, const mjModel* ref, mjtObj type, int n_ours, int n_ref,
                                const std::string& kind, Tally& tally) {
  std::map<std::string, int> ref_ids;
  for (int i = 0; i < n_ref; ++i) ref_ids.emplace(object_key(ref, type, i), i);
  std::vector<Pair> pairs;
  std::map<std::string, int> our_ids;
  for (int i = 0; i < n_ours; ++i) {
    const std::string key = object_key(ours, type, i);
    our_ids.emplace(key, i);
    const auto found = ref_ids.find(key);
    if (found == ref_ids.end()) {
      tally.only_in(kind + " " + key, true);
    } else {
      pairs.push_back({key, i, found->second});
    }
  }
  for (int i = 0; i < n_ref; ++i) {
    const std::string key = object_key(ref, type, i);
    if (our_ids.count(key) == 0) tally.only_in(kind + " " + key, false);
  }
  return pairs;
}

// ---------------------------------------------------------------------------
// Static comparisons, one per kind of figure
// ---------------------------------------------------------------------------

void compare_sizes(const mjModel* ours, const mjModel* ref, Tally& tally) {
  tally.section("sizes");
  tally.integer("nq", ours->nq, ref->nq);
  tally.integer("nv", ours->nv, ref->nv);
  tally.integer("nu", ours->nu, ref->nu);
  tally.integer("na", ours->na, ref->na);
  tally.integer("nbody (with world)", ours->nbody, ref->nbody);
  tally.integer("njnt", ours->njnt, ref->njnt);
  tally.integer("ngeom", ours->ngeom, ref->ngeom);
  tally.integer("ntendon", ours->ntendon, ref->ntendon);
  tally.integer("neq", ours->neq, ref->neq);
  tally.integer("npair", ours->npair, ref->npair);
  tally.integer("nexclude", ours->nexclude, ref->nexclude);
  tally.real("total mass", mj_getTotalmass(ours), mj_getTotalmass(ref));
}

void compare_options(const mjModel* ours, const mjModel* ref, Tally& tally) {
  const mjOption& a = ours->opt;
  const mjOption& b = ref->opt;
  tally.section("options");
  tally.real("timestep", a.timestep, b.timestep);
  tally.word("integrator", integrator_name(a.integrator), integrator_name(b.integrator));
  tally.reals("gravity", slice(a.gravity, 3), slice(b.gravity, 3));
  tally.reals("wind", slice(a.wind, 3), slice(b.wind, 3));
  tally.real("density (medium)", a.density, b.density);
  tally.real("viscosity", a.viscosity, b.viscosity);
  tally.word("solver", solver_name(a.solver), solver_name(b.solver));
  tally.integer("iterations", a.iterations, b.iterations);
  tally.real("tolerance", a.tolerance, b.tolerance);
  tally.integer("noslip_iterations", a.noslip_iterations, b.noslip_iterations);
  tally.word("cone", cone_name(a.cone), cone_name(b.cone));
  tally.word("jacobian", jacobian_name(a.jacobian), jacobian_name(b.jacobian));
  tally.real("impratio", a.impratio, b.impratio);
  tally.integer("collision", a.collision, b.collision);
  tally.integer("disableflags", a.disableflags, b.disableflags);
  tally.integer("enableflags", a.enableflags, b.enableflags);
}

// The joint order as one figure: "same (N joints)" when the names agree
// index by index, otherwise the first index where they part.
void compare_joint_order(const mjModel* a, const mjModel* b, Tally& tally) {
  const int n = std::max(a->njnt, b->njnt);
  for (int j = 0; j < n; ++j) {
    const std::string name_a = j < a->njnt ? object_key(a, mjOBJ_JOINT, j) : "(end)";
    const std::string name_b = j < b->njnt ? object_key(b, mjOBJ_JOINT, j) : "(end)";
    if (name_a != name_b) {
      tally.word("joint order at index " + std::to_string(j), name_a, name_b);
      return;
    }
  }
  const std::string same = "same (" + std::to_string(n) + " joints)";
  tally.word("joint order", same, same);
}

// qpos0 and the order of the joints in qpos: the trajectories are compared
// index by index, and observations take qpos as it is.
void compare_initial_state(const mjModel* ours, const mjModel* ref, Tally& tally) {
  tally.section("initial state (qpos0 after mj_resetData, joint order)");
  compare_joint_order(ours, ref, tally);
  tally.reals("qpos0", slice(ours->qpos0, ours->nq), slice(ref->qpos0, ref->nq));
}

void compare_bodies(const Loaded& ours, const Loaded& ref, Tally& tally) {
  const mjModel* a = ours.model.get();
  const mjModel* b = ref.model.get();
  tally.section("bodies (by name; inertia = principal moments; com = world centre of mass at qpos0)");
  for (const Pair& p : match_by_name(a, b, mjOBJ_BODY, a->nbody, b->nbody, "body", tally)) {
    const std::string label = "body " + p.key;
    tally.word(label + " parent", object_key(a, mjOBJ_BODY, a->body_parentid[p.ours]),
               object_key(b, mjOBJ_BODY, b->body_parentid[p.ref]));
    tally.real(label + " mass", a->body_mass[p.ours], b->body_mass[p.ref]);
    tally.reals(label + " inertia", slice(a->body_inertia + 3 * p.ours, 3), slice(b->body_inertia + 3 * p.ref, 3));
    tally.reals(label + " com", slice(ours.data->xipos + 3 * p.ours, 3), slice(ref.data->xipos + 3 * p.ref, 3));
  }
}

int joint_dofs(int type) {
  switch (type) {
    case mjJNT_FREE: return 6;
    case mjJNT_BALL: return 3;
    default: return 1;
  }
}

int joint_coordinates(int type) {
  switch (type) {
    case mjJNT_FREE: return 7;
    case mjJNT_BALL: return 4;
    default: return 1;
  }
}

void compare_joint(const Loaded& ours, const Loaded& ref, const Pair& p, Tally& tally) {
  const mjModel* a = ours.model.get();
  const mjModel* b = ref.model.get();
  const int i = p.ours;
  const int j = p.ref;
  const std::string label = "joint " + p.key;
  const int type = a->jnt_type[i];
  tally.word(label + " type", joint_type_name(type), joint_type_name(b->jnt_type[j]));
  tally.word(label + " body", object_key(a, mjOBJ_BODY, a->jnt_bodyid[i]), object_key(b, mjOBJ_BODY, b->jnt_bodyid[j]));
  if (type != b->jnt_type[j]) return;  // the rest depends on the type

  const int nqj = joint_coordinates(type);
  const int nvj = joint_dofs(type);
  const int qa = a->jnt_qposadr[i], qb = b->jnt_qposadr[j];
  const int va = a->jnt_dofadr[i], vb = b->jnt_dofadr[j];
  tally.integer(label + " qpos index", qa, qb);
  tally.reals(label + " qpos0 (ref)", slice(a->qpos0 + qa, nqj), slice(b->qpos0 + qb, nqj));
  tally.integer(label + " limited", a->jnt_limited[i], b->jnt_limited[j]);
  if (a->jnt_limited[i] && b->jnt_limited[j]) {
    tally.reals(label + " range", slice(a->jnt_range + 2 * i, 2), slice(b->jnt_range + 2 * j, 2));
    tally.reals(label + " solreflimit", slice(a->jnt_solref + mjNREF * i, mjNREF), slice(b->jnt_solref + mjNREF * j, mjNREF));
    tally.reals(label + " solimplimit", slice(a->jnt_solimp + mjNIMP * i, mjNIMP), slice(b->jnt_solimp + mjNIMP * j, mjNIMP));
    tally.real(label + " margin", a->jnt_margin[i], b->jnt_margin[j]);
  }
  tally.reals(label + " armature", slice(a->dof_armature + va, nvj), slice(b->dof_armature + vb, nvj));
  tally.reals(label + " damping", slice(a->dof_damping + va, nvj), slice(b->dof_damping + vb, nvj));
  tally.reals(label + " frictionloss", slice(a->dof_frictionloss + va, nvj), slice(b->dof_frictionloss + vb, nvj));
  tally.real(label + " stiffness", a->jnt_stiffness[i], b->jnt_stiffness[j]);
  if (a->jnt_stiffness[i] != 0 || b->jnt_stiffness[j] != 0) {
    tally.reals(label + " springref", slice(a->qpos_spring + qa, nqj), slice(b->qpos_spring + qb, nqj));
  }
  // World axis at qpos0 (a slide's anchor has no effect, a ball has no axis).
  if (type == mjJNT_HINGE || type == mjJNT_SLIDE) {
    tally.reals(label + " world axis", slice(ours.data->xaxis + 3 * i, 3), slice(ref.data->xaxis + 3 * j, 3));
  }
  if (type == mjJNT_HINGE || type == mjJNT_BALL) {
    tally.reals(label + " world anchor", slice(ours.data->xanchor + 3 * i, 3), slice(ref.data->xanchor + 3 * j, 3));
  }
}

void compare_joints(const Loaded& ours, const Loaded& ref, Tally& tally) {
  const mjModel* a = ours.model.get();
  const mjModel* b = ref.model.get();
  tally.section("joints (by name; world axis/anchor at qpos0)");
  for (const Pair& p : match_by_name(a, b, mjOBJ_JOINT, a->njnt, b->njnt, "joint", tally)) {
    compare_joint(ours, ref, p, tally);
  }
}

// The size entries that mean something for a geom type.
int geom_size_count(int type) {
  switch (type) {
    case mjGEOM_SPHERE: return 1;
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER: return 2;
    case mjGEOM_PLANE:
    case mjGEOM_ELLIPSOID:
    case mjGEOM_BOX: return 3;
    default: return 0;  // meshes and height fields: sizes come from the asset
  }
}

// The part of a geom's world orientation that its shape can tell apart:
// nothing for a sphere, the axis up to its sign for a capsule or a cylinder,
// the normal for a plane, the whole frame otherwise.
std::vector<double> geom_orientation(const mjData* d, int id, int type) {
  const mjtNum* R = d->geom_xmat + 9 * id;
  std::vector<double> z = {R[2], R[5], R[8]};
  switch (type) {
    case mjGEOM_SPHERE: return {};
    case mjGEOM_CAPSULE:
    case mjGEOM_CYLINDER: {
      const auto largest = std::max_element(z.begin(), z.end(), [](double u, double v) { return std::fabs(u) < std::fabs(v); });
      if (*largest < 0) for (double& c : z) c = -c;
      return z;
    }
    case mjGEOM_PLANE: return z;
    default: return slice(R, 9);
  }
}

void compare_geom(const Loaded& ours, const Loaded& ref, const Pair& p, Tally& tally) {
  const mjModel* a = ours.model.get();
  const mjModel* b = ref.model.get();
  const int i = p.ours;
  const int j = p.ref;
  const std::string label = "geom " + p.key;
  const int type = a->geom_type[i];
  tally.word(label + " type", geom_type_name(type), geom_type_name(b->geom_type[j]));
  tally.word(label + " body", object_key(a, mjOBJ_BODY, a->geom_bodyid[i]), object_key(b, mjOBJ_BODY, b->geom_bodyid[j]));
  tally.reals(label + " friction", slice(a->geom_friction + 3 * i, 3), slice(b->geom_friction + 3 * j, 3));
  tally.integer(label + " condim", a->geom_condim[i], b->geom_condim[j]);
  tally.integer(label + " contype", a->geom_contype[i], b->geom_contype[j]);
  tally.integer(label + " conaffinity", a->geom_conaffinity[i], b->geom_conaffinity[j]);
  tally.integer(label + " priority", a->geom_priority[i], b->geom_priority[j]);
  tally.real(label + " solmix", a->geom_solmix[i], b->geom_solmix[j]);
  tally.reals(label + " solref", slice(a->geom_solref + mjNREF * i, mjNREF), slice(b->geom_solref + mjNREF * j, mjNREF));
  tally.reals(label + " solimp", slice(a->geom_solimp + mjNIMP * i, mjNIMP), slice(b->geom_solimp + mjNIMP * j, mjNIMP));
  tally.real(label + " margin", a->geom_margin[i], b->geom_margin[j]);
  tally.real(label + " gap", a->geom_gap[i], b->geom_gap[j]);
  if (type != b->geom_type[j]) return;  // shape figures depend on the type
  const int n_size = geom_size_count(type);
  if (n_size > 0) tally.reals(label + " size", slice(a->geom_size + 3 * i, n_size), slice(b->geom_size + 3 * j, n_size));
  tally.reals(label + " world pos", slice(ours.data->geom_xpos + 3 * i, 3), slice(ref.data->geom_xpos + 3 * j, 3));
  const std::vector<double> orientation_ours = geom_orientation(ours.data.get(), i, type);
  if (!orientation_ours.empty()) {
    tally.reals(label + (type == mjGEOM_PLANE ? " world normal" : type == mjGEOM_CAPSULE || type == mjGEOM_CYLINDER ? " world axis" : " world frame"),
                orientation_ours, geom_orientation(ref.data.get(), j, type));
  }
}

void compare_geoms(const Loaded& ours, const Loaded& ref, Tally& tally) {
  const mjModel* a = ours.model.get();
  const mjModel* b = ref.model.get();
  tally.section("geoms (by name; world placement at qpos0)");
  for (const Pair& p : match_by_name(a, b, mjOBJ_GEOM, a->ngeom, b->ngeom, "geom", tally)) {
    compare_geom(ours, ref, p, tally);
  }
}

// The name of what an actuator drives (a joint, a tendon, ...).
std::string actuator_target(const mjModel* m, int id) {
  const int target = m->actuator_trnid[2 * id];
  switch (m->actuator_trntype[id]) {
    case mjTRN_JOINT:
    case mjTRN_JOINTINPARENT: return object_key(m, mjOBJ_JOINT, target);
    case mjTRN_TENDON: return object_key(m, mjOBJ_TENDON, target);
    case mjTRN_SITE: return object_key(m, mjOBJ_SITE, target);
    default: return "#" + std::to_string(target);
  }
}

void compare_actuator(const mjModel* a, const mjModel* b, int i, Tally& tally) {
  const std::string label = "actuator " + std::to_string(i);
  const char* name_a = mj_id2name(a, mjOBJ_ACTUATOR, i);
  const char* name_b = mj_id2name(b, mjOBJ_ACTUATOR, i);
  if (name_b != nullptr) tally.word(label + " name", name_a ? name_a : "(none)", name_b);
  tally.word(label + " transmission", transmission_name(a->actuator_trntype[i]), transmission_name(b->actuator_trntype[i]));
  tally.word(label + " acts on", actuator_target(a, i), actuator_target(b, i));
  tally.reals(label + " gear", slice(a->actuator_gear + 6 * i, 6), slice(b->actuator_gear + 6 * i, 6));
  tally.integer(label + " ctrllimited", a->actuator_ctrllimited[i], b->actuator_ctrllimited[i]);
  if (a->actuator_ctrllimited[i] && b->actuator_ctrllimited[i]) {
    tally.reals(label + " ctrlrange", slice(a->actuator_ctrlrange + 2 * i, 2), slice(b->actuator_ctrlrange + 2 * i, 2));
  }
  tally.integer(label + " forcelimited", a->actuator_forcelimited[i], b->actuator_forcelimited[i]);
  if (a->actuator_forcelimited[i] && b->actuator_forcelimited[i]) {
    tally.reals(label + " forcerange", slice(a->actuator_forcerange + 2 * i, 2), slice(b->actuator_forcerange + 2 * i, 2));
  }
  tally.integer(label + " dyntype", a->actuator_dyntype[i], b->actuator_dyntype[i]);
  tally.integer(label + " gaintype", a->actuator_gaintype[i], b->actuator_gaintype[i]);
  tally.integer(label + " biastype", a->actuator_biastype[i], b->actuator_biastype[i]);
  tally.reals(label + " gainprm[0:3]", slice(a->actuator_gainprm + mjNGAIN * i, 3), slice(b->actuator_gainprm + mjNGAIN * i, 3));
  tally.reals(label + " biasprm[0:3]", slice(a->actuator_biasprm + mjNBIAS * i, 3), slice(b->actuator_biasprm + mjNBIAS * i, 3));
}

void compare_actuators(const mjModel* a, const mjModel* b, Tally& tally) {
  tally.section("actuators (by index)");
  const int n = std::min(a->nu, b->nu);
  for (int i = 0; i < n; ++i) compare_actuator(a, b, i, tally);
  for (int i = n; i < a->nu; ++i) tally.only_in("actuator " + std::to_string(i), true);
  for (int i = n; i < b->nu; ++i) tally.only_in("actuator " + std::to_string(i), false);
}

// A tendon's path as text: "joint:coef" or "type:object" per element.
std::string tendon_path(const mjModel* m, int id) {
  std::string text;
  for (int w = m->tendon_adr[id]; w < m->tendon_adr[id] + m->tendon_num[id]; ++w) {
    if (!text.empty()) text += " ";
    if (m->wrap_type[w] == mjWRAP_JOINT) {
      text += object_key(m, mjOBJ_JOINT, m->wrap_objid[w]) + ":" + format_real(m->wrap_prm[w]);
    } else {
      text += "type" + std::to_string(m->wrap_type[w]) + ":" + std::to_string(m->wrap_objid[w]);
    }
  }
  return text;
}

void compare_tendons(const mjModel* a, const mjModel* b, Tally& tally) {
  if (a->ntendon == 0 && b->ntendon == 0) return;
  tally.section("tendons (by name)");
  for (const Pair& p : match_by_name(a, b, mjOBJ_TENDON, a->ntendon, b->ntendon, "tendon", tally)) {
    const int i = p.ours;
    const int j = p.ref;
    const std::string label = "tendon " + p.key;
    tally.word(label + " path", tendon_path(a, i), tendon_path(b, j));
    tally.integer(label + " limited", a->tendon_limited[i], b->tendon_limited[j]);
    if (a->tendon_limited[i] && b->tendon_limited[j]) {
      tally.reals(label + " range", slice(a->tendon_range + 2 * i, 2), slice(b->tendon_range + 2 * j, 2));
    }
    tally.real(label + " stiffness", a->tendon_stiffness[i], b->tendon_stiffness[j]);
    tally.real(label + " damping", a->tendon_damping[i], b->tendon_damping[j]);
    tally.real(label + " frictionloss", a->tendon_frictionloss[i], b->tendon_frictionloss[j]);
    tally.real(label + " lengthspring", a->tendon_lengthspring[i], b->tendon_lengthspring[j]);
  }
}

// ---------------------------------------------------------------------------
// Dynamics
// ---------------------------------------------------------------------------

// SplitMix64: a small seeded generator, so the control sequence depends on
// the seed alone (not on the standard library's distributions).
class ControlNoise {
 public:
  explicit ControlNoise(uint64_t seed) : state_(seed) {}

  // Uniform in [0, 1).
  double next_unit() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }

 private:
  uint64_t state_;
};

// ctrl = lo + u (hi - lo) in each actuator's ctrlrange ([-1, 1] when the
// control is not limited).
void set_controls(const mjModel* m, mjData* d, const std::vector<double>& unit) {
  for (int i = 0; i < m->nu; ++i) {
    const bool limited = m->actuator_ctrllimited[i] != 0;
    const double lo = limited ? m->actuator_ctrlrange[2 * i] : -1.0;
    const double hi = limited ? m->actuator_ctrlrange[2 * i + 1] : 1.0;
    d->ctrl[i] = lo + unit[i] * (hi - lo);
  }
}

double max_abs_difference(const mjtNum* a, const mjtNum* b, int n) {
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double difference = std::fabs(a[i] - b[i]);
    if (std::isnan(difference)) return INFINITY;
    worst = std::max(worst, difference);
  }
  return worst;
}

// Warnings that mean MuJoCo reset the simulation (so the rest of the run
// compares nothing) are failures; the others are only shown.
bool report_warnings(const char* role, const mjData* d) {
  bool reset = false;
  std::string text;
  for (int w = 0; w < mjNWARNING; ++w) {
    if (d->warning[w].number == 0) continue;
    text += " " + warning_name(w) + "=" + std::to_string(d->warning[w].number);
    reset = reset || w == mjWARN_BADQPOS || w == mjWARN_BADQVEL || w == mjWARN_BADQACC;
  }
  std::printf("  MuJoCo warnings, %s:%s\n", role, text.empty() ? " none" : text.c_str());
  return reset;
}

std::vector<long> checkpoints(long steps) {
  std::vector<long> points;
  for (long s : {1L, 10L, 100L, steps}) {
    if (s <= steps && (points.empty() || points.back() < s)) points.push_back(s);
  }
  return points;
}

struct TrajectoryResult {
  bool compared = false;       // the models have the same nq, nv and nu
  bool simulation_reset = false;
  long checked_steps = 0;      // min(100, N)
  double qpos_at_check = 0.0;  // max |qpos diff| over control steps 1..checked_steps
  double qvel_at_check = 0.0;
  double qpos_overall = 0.0;   // over all N steps
  double qvel_overall = 0.0;
};

TrajectoryResult compare_trajectories(const Loaded& ours, const Loaded& ref, const Options& options) {
  const mjModel* a = ours.model.get();
  const mjModel* b = ref.model.get();
  std::printf("\n== trajectory (%ld control steps, frame skip %ld, seed %llu, dt %.6g / %.6g)\n", options.steps,
              options.frame_skip, static_cast<unsigned long long>(options.seed), a->opt.timestep * options.frame_skip,
              b->opt.timestep * options.frame_skip);
  TrajectoryResult result;
  if (a->nq != b->nq || a->nv != b->nv || a->nu != b->nu) {
    std::printf("  not run: nq, nv or nu differ\n");
    return result;
  }
  result.compared = true;
  result.checked_steps = std::min<long>(kTrajectoryCheckStep, options.steps);

  DataPtr da(mj_makeData(a));
  DataPtr db(mj_makeData(b));
  mj_resetData(a, da.get());
  mj_resetData(b, db.get());
  std::printf("  step %7d  |dqpos| %.3e  |dqvel| %.3e  (initial state)\n", 0,
              max_abs_difference(da->qpos, db->qpos, a->nq), max_abs_difference(da->qvel, db->qvel, a->nv));

  ControlNoise noise(options.seed);
  std::vector<double> unit(static_cast<size_t>(a->nu));
  const std::vector<long> points = checkpoints(options.steps);
  size_t next_point = 0;
  for (long step = 1; step <= options.steps; ++step) {
    for (double& u : unit) u = noise.next_unit();
    set_controls(a, da.get(), unit);
    set_controls(b, db.get(), unit);
    for (long k = 0; k < options.frame_skip; ++k) {
      mj_step(a, da.get());
      mj_step(b, db.get());
    }
    const double dq = max_abs_difference(da->qpos, db->qpos, a->nq);
    const double dv = max_abs_difference(da->qvel, db->qvel, a->nv);
    result.qpos_overall = std::max(result.qpos_overall, dq);
    result.qvel_overall = std::max(result.qvel_overall, dv);
    if (step == result.checked_steps) {
      result.qpos_at_check = result.qpos_overall;
      result.qvel_at_check = result.qvel_overall;
    }
    if (next_point < points.size() && step == points[next_point]) {
      std::printf("  step %7ld  |dqpos| %.3e  |dqvel| %.3e  (max so far: %.3e, %.3e)\n", step, dq, dv,
                  result.qpos_overall, result.qvel_overall);
      ++next_point;
    }
  }
  const bool reset_ours = report_warnings("ours", da.get());
  const bool reset_ref = report_warnings("reference", db.get());
  result.simulation_reset = reset_ours || reset_ref;
  return result;
}

// ---------------------------------------------------------------------------
// Verdict
// ---------------------------------------------------------------------------

bool print_verdict(const Tally& tally, const TrajectoryResult& trajectory) {
  std::printf("\n== summary\n");
  const bool static_ok = tally.mismatches() == 0;
  std::printf("%s static figures: %d of %d match (relative tolerance %g)\n", static_ok ? "PASS" : "FAIL",
              tally.checks() - tally.mismatches(), tally.checks(), kRelativeTolerance);

  bool dynamic_ok = false;
  if (!trajectory.compared) {
    std::printf("FAIL trajectory: not compared (nq, nv or nu differ)\n");
  } else {
    dynamic_ok = trajectory.qpos_at_check < kTrajectoryTolerance && !trajectory.simulation_reset;
    std::printf("%s trajectory: max |qpos diff| over control steps 1..%ld = %.3e (limit %g), max |qvel diff| = %.3e%s\n",
                dynamic_ok ? "PASS" : "FAIL", trajectory.checked_steps, trajectory.qpos_at_check, kTrajectoryTolerance,
                trajectory.qvel_at_check, trajectory.simulation_reset ? "; MuJoCo reset a simulation" : "");
    std::printf("     whole run: max |qpos diff| = %.3e, max |qvel diff| = %.3e\n", trajectory.qpos_overall,
                trajectory.qvel_overall);
  }
  const bool pass = static_ok && dynamic_ok;
  std::printf("%s\n", pass ? "PASS" : "FAIL");
  return pass;
}

}  // namespace

int main(int argc, char** argv) {
  const std::optional<Options> options = parse_options(argc, argv);
  if (!options) return kExitError;
  install_mujoco_handlers();

  const std::optional<Loaded> ours = load_model(options->ours_path, "our model");
  const std::optional<Loaded> ref = load_model(options->ref_path, "the reference model");
  if (!ours || !ref) return kExitError;

  std::printf("opac_compare_models (MuJoCo %s)\n  ours:      %s\n  reference: %s\n", mj_versionString(),
              options->ours_path.c_str(), options->ref_path.c_str());
  std::printf("  %-34s %-28s %-28s\n", "figure", "ours", "reference");

  const mjModel* a = ours->model.get();
  const mjModel* b = ref->model.get();
  Tally tally;
  compare_sizes(a, b, tally);
  compare_options(a, b, tally);
  compare_initial_state(a, b, tally);
  compare_bodies(*ours, *ref, tally);
  compare_joints(*ours, *ref, tally);
  compare_geoms(*ours, *ref, tally);
  compare_actuators(a, b, tally);
  compare_tendons(a, b, tally);
  const TrajectoryResult trajectory = compare_trajectories(*ours, *ref, *options);
  return print_verdict(tally, trajectory) ? kExitPass : kExitFail;
}
