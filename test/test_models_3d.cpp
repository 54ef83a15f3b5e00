// Tests of the 3D benchmark models, models/ant.xml and models/humanoid.xml.
//
// 1. Figures: nq, nv, nu, every body's mass, the total mass, timestep,
//    integrator (and solver, iterations, actuator gears and control ranges)
//    against literals recorded from the Gym -v2 reference models.
// 2. Stability: 200 control steps (frame skip 5) under a fixed pseudo-random
//    control sequence, uniform within each actuator's ctrlrange, from the
//    initial state; qpos, qvel (and cfrc_ext) must stay finite and MuJoCo must
//    not have flagged bad accelerations (mj_step silently resets the state
//    when it does, which would hide a blow-up from the finiteness check).
//
// OPAC_MODEL_DIR (absolute path of the models folder) is defined by CMake.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "opac/sim/mujoco_ptr.hpp"

#ifndef OPAC_MODEL_DIR
#error "OPAC_MODEL_DIR must be defined (absolute path of the models folder)"
#endif

namespace {

using ModelPtr = opac::MjModelPtr;
using DataPtr = opac::MjDataPtr;

ModelPtr loadModel(const std::string& file, std::string* error) {
  const std::string path = std::string(OPAC_MODEL_DIR) + "/" + file;
  char err[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
  if (!m) *error = path + ": " + err;
  return ModelPtr(m);
}

// A body of the figure table: either named, or (Gym leaves the Ant's shins
// unnamed) identified as the only child of a named body.
struct BodyMass {
  const char* name;         // body name, or nullptr
  const char* parent_name;  // used when name == nullptr
  double mass;
};

struct ActuatorFigure {
  double gear;
  double ctrl_lo, ctrl_hi;
};

struct ModelFigures {
  const char* file;
  int nq, nv, nu, nbody;
  double timestep;
  int integrator;
  int solver;
  int iterations;
  std::vector<BodyMass> bodies;  // every body but the world
  double total_mass;
  std::vector<ActuatorFigure> actuators;
};

// ---------------------------------------------------------------------------
// Gym -v2 reference figures, recorded from the reference models
// (Gym's -v2 ant.xml and humanoid.xml, openai/gym
// gym/envs/mujoco/assets) as compiled by MuJoCo 2.2.2 (printed with %.17g).
// ---------------------------------------------------------------------------
const ModelFigures kAntFigures = {
    "ant.xml",
    /*nq=*/15, /*nv=*/14, /*nu=*/8, /*nbody=*/14,
    /*timestep=*/0.01, /*integrator=*/mjINT_RK4,
    /*solver=*/mjSOL_NEWTON, /*iterations=*/100,  // MuJoCo defaults
    {
        {"torso", nullptr, 0.32724923474893675},
        {"front_left_leg", nullptr, 0.039157753728466707},
        {"aux_1", nullptr, 0.039157753728466707},
        {nullptr, "aux_1", 0.067592204532680264},
        {"front_right_leg", nullptr, 0.039157753728466707},
        {"aux_2", nullptr, 0.039157753728466707},
        {nullptr, "aux_2", 0.067592204532680264},
        {"back_leg", nullptr, 0.039157753728466707},
        {"aux_3", nullptr, 0.039157753728466707},
        {nullptr, "aux_3", 0.067592204532680264},
        {"right_back_leg", nullptr, 0.039157753728466707},
        {"aux_4", nullptr, 0.039157753728466707},
        {nullptr, "aux_4", 0.067592204532680264},
    },
    /*total_mass=*/0.91088008270739151,
    {
        {150, -1, 1}, {150, -1, 1}, {150, -1, 1}, {150, -1, 1},
        {150, -1, 1}, {150, -1, 1}, {150, -1, 1}, {150, -1, 1},
    },
};

const ModelFigures kHumanoidFigures = {
    "humanoid.xml",
    /*nq=*/24, /*nv=*/23, /*nu=*/17, /*nbody=*/14,
    /*timestep=*/0.003, /*integrator=*/mjINT_RK4,
    /*solver=*/mjSOL_PGS, /*iterations=*/50,
    {
        {"torso", nullptr, 8.9074623704782621},
        {"lwaist", nullptr, 2.2619467105846511},
        {"pelvis", nullptr, 6.6161941284601031},
        {"right_thigh", nullptr, 4.7517509288062421},
        {"right_shin", nullptr, 2.7556961671836424},
        {"right_foot", nullptr, 1.7671458676442586},
        {"left_thigh", nullptr, 4.7517509288062421},
        {"left_shin", nullptr, 2.7556961671836424},
        {"left_foot", nullptr, 1.7671458676442586},
        {"right_upper_arm", nullptr, 1.6610804848382084},
        {"right_lower_arm", nullptr, 1.2295401928310803},
        {"left_upper_arm", nullptr, 1.6610804848382084},
        {"left_lower_arm", nullptr, 1.2295401928310803},
    },
    /*total_mass=*/42.116030492129887,
    {
        // abdomen_y, abdomen_z, abdomen_x
        {100, -0.4, 0.4}, {100, -0.4, 0.4}, {100, -0.4, 0.4},
        // right_hip_x, right_hip_z, right_hip_y, right_knee
        {100, -0.4, 0.4}, {100, -0.4, 0.4}, {300, -0.4, 0.4}, {200, -0.4, 0.4},
        // left_hip_x, left_hip_z, left_hip_y, left_knee
        {100, -0.4, 0.4}, {100, -0.4, 0.4}, {300, -0.4, 0.4}, {200, -0.4, 0.4},
        // right_shoulder1, right_shoulder2, right_elbow
        {25, -0.4, 0.4}, {25, -0.4, 0.4}, {25, -0.4, 0.4},
        // left_shoulder1, left_shoulder2, left_elbow
        {25, -0.4, 0.4}, {25, -0.4, 0.4}, {25, -0.4, 0.4},
    },
};

constexpr int kFrameSkip = 5;
constexpr int kControlSteps = 200;

// Masses are compiled from geom volumes and densities; allow rounding only.
double massTolerance(double mass) { return 1e-10 * std::max(1.0, std::fabs(mass)); }

// Id of the body of a figure-table row, -1 if not found (or not unique).
int findBody(const mjModel* m, const BodyMass& b) {
  if (b.name) return mj_name2id(m, mjOBJ_BODY, b.name);
  const int parent = mj_name2id(m, mjOBJ_BODY, b.parent_name);
  if (parent < 0) return -1;
  int found = -1;
  for (int i = 1; i < m->nbody; ++i) {
    if (m->body_parentid[i] == parent) {
      if (found >= 0) return -1;
      found = i;
    }
  }
  return found;
}

void checkFigures(const ModelFigures& f) {
  std::string error;
  ModelPtr m = loadModel(f.file, &error);
  ASSERT_TRUE(m) << error;

  EXPECT_EQ(m->nq, f.nq);
  EXPECT_EQ(m->nv, f.nv);
  EXPECT_EQ(m->nu, f.nu);
  EXPECT_EQ(m->nbody, f.nbody);
  EXPECT_DOUBLE_EQ(m->opt.timestep, f.timestep);
  EXPECT_EQ(m->opt.integrator, f.integrator);
  EXPECT_EQ(m->opt.solver, f.solver);
  EXPECT_EQ(m->opt.iterations, f.iterations);

  // Every body of the model is in the table exactly once.
  ASSERT_EQ(static_cast<int>(f.bodies.size()), m->nbody - 1);
  std::vector<int> seen(m->nbody, 0);
  for (const BodyMass& b : f.bodies) {
    const std::string label = b.name ? b.name : std::string("child of ") + b.parent_name;
    const int id = findBody(m.get(), b);
    ASSERT_GT(id, 0) << "body not found: " << label;
    ++seen[id];
    EXPECT_NEAR(m->body_mass[id], b.mass, massTolerance(b.mass)) << "body " << label;
  }
  for (int i = 1; i < m->nbody; ++i) EXPECT_EQ(seen[i], 1) << "body id " << i;

  EXPECT_NEAR(mj_getTotalmass(m.get()), f.total_mass, massTolerance(f.total_mass));

  ASSERT_EQ(static_cast<int>(f.actuators.size()), m->nu);
  for (int i = 0; i < m->nu; ++i) {
    EXPECT_DOUBLE_EQ(m->actuator_gear[6 * i], f.actuators[i].gear) << "actuator " << i;
    EXPECT_TRUE(m->actuator_ctrllimited[i]) << "actuator " << i;
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * i], f.actuators[i].ctrl_lo) << "actuator " << i;
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * i + 1], f.actuators[i].ctrl_hi)
        << "actuator " << i;
  }
}

bool allFinite(const mjtNum* x, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

// Uniform in [0, 1) from the 53 high bits of a std::mt19937_64 draw: the
// engine's output is fixed by the standard, so the sequence is the same on
// every platform (std::uniform_real_distribution's is not).
double unit(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

void checkRandomControlStaysFinite(const char* file) {
  std::string error;
  ModelPtr m = loadModel(file, &error);
  ASSERT_TRUE(m) << error;
  DataPtr d(mj_makeData(m.get()));
  ASSERT_TRUE(d);
  mj_forward(m.get(), d.get());

  std::mt19937_64 rng(20240601u);
  for (int step = 0; step < kControlSteps; ++step) {
    for (int j = 0; j < m->nu; ++j) {
      const double lo = m->actuator_ctrlrange[2 * j];
      const double hi = m->actuator_ctrlrange[2 * j + 1];
      d->ctrl[j] = lo + (hi - lo) * unit(rng);
    }
    for (int k = 0; k < kFrameSkip; ++k) mj_step(m.get(), d.get());
    mj_rnePostConstraint(m.get(), d.get());  // fills cfrc_ext, as the tasks do

    ASSERT_TRUE(allFinite(d->qpos, m->nq)) << file << ": qpos not finite at step " << step;
    ASSERT_TRUE(allFinite(d->qvel, m->nv)) << file << ": qvel not finite at step " << step;
    ASSERT_TRUE(allFinite(d->cfrc_ext, 6 * m->nbody))
        << file << ": cfrc_ext not finite at step " << step;
    ASSERT_EQ(d->warning[mjWARN_BADQACC].number, 0)
        << file << ": MuJoCo reset the state after bad accelerations at step " << step;
    ASSERT_EQ(d->warning[mjWARN_BADQPOS].number, 0) << file << " step " << step;
    ASSERT_EQ(d->warning[mjWARN_BADQVEL].number, 0) << file << " step " << step;
  }
  EXPECT_NEAR(d->time, kControlSteps * kFrameSkip * m->opt.timestep, 1e-9);
}

}  // namespace

TEST(Models3D, AntFigures) { checkFigures(kAntFigures); }

TEST(Models3D, HumanoidFigures) { checkFigures(kHumanoidFigures); }

TEST(Models3D, AntRandomControlStaysFinite) { checkRandomControlStaysFinite("ant.xml"); }

TEST(Models3D, HumanoidRandomControlStaysFinite) {
  checkRandomControlStaysFinite("humanoid.xml");
}
