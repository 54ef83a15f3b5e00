// Our MuJoCo models (models/*.xml) against the Gym -v2 reference figures.
//
// One table row per model. For every row, ModelTable checks:
//   Figures: the model loads; nq, nv, nu, timestep, integrator, qpos0, the
//            mass of every body (by name; the row lists all of them) and the
//            total mass equal the figures recorded in the row.
//   Rollout: from the initial state (mj_resetData), 200 control steps of a
//            fixed pseudo-random control sequence (uniform in each
//            actuator's ctrlrange, held for the task's frame skip) keep qpos
//            and qvel finite, and MuJoCo never has to reset the simulation.
//
// The figures were printed from the REFERENCE models
// (Gym's -v2 model files) loaded in MuJoCo 2.2.2 and pasted here as
// literals; frame skips are the tasks' (docs/tasks.md). The
// full comparison (inertias, joints, geoms, actuators, trajectories) is the
// developer tool opac_compare_models.
//
// The table machinery (ModelRow, ModelTable and its two tests) is in the
// first part of this file; the rows of the planar tasks and the inverted
// pendulum are in the second. Rows for further models (ant, humanoid) can be
// added by instantiating ModelTable with another row table.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "opac/sim/mujoco_ptr.hpp"
#include "opac/util/random.hpp"

namespace opac_test {

// ===========================================================================
// Table machinery
// ===========================================================================

struct BodyMass {
  const char* body;
  double mass;  // kg
};

struct ModelRow {
  const char* name;  // test name suffix
  const char* file;  // relative to OPAC_MODEL_DIR
  int nq;
  int nv;
  int nu;
  double timestep;             // s
  mjtIntegrator integrator;
  std::vector<double> qpos0;   // initial qpos after mj_resetData
  std::vector<BodyMass> bodies;  // every body but the world body
  double total_mass;           // kg
  int frame_skip;              // mj_step calls per control step (tasks.md)
};

// Masses, and the total, are compared to 1e-9 relative: our models place the
// same geoms with other rounding than the reference's global coordinates.
constexpr double kMassRelativeTolerance = 1e-9;
constexpr int kRolloutControlSteps = 200;
constexpr uint64_t kRolloutSeed = 20240601;

using ModelPtr = opac::MjModelPtr;
using DataPtr = opac::MjDataPtr;

inline std::string model_path(const ModelRow& row) { return std::string(OPAC_MODEL_DIR) + "/" + row.file; }

// Loads a row's model; null (with the loader's message in *error) on failure.
inline ModelPtr load_model(const ModelRow& row, std::string* error) {
  char text[1024] = "";
  ModelPtr model(mj_loadXML(model_path(row).c_str(), nullptr, text, sizeof(text)));
  *error = text;
  return model;
}

// MuJoCo's default warning handler also writes MUJOCO_LOG.TXT into the
// working directory; the tests read the warning counters instead.
inline void print_mujoco_warning(const char* message) { std::fprintf(stderr, "mujoco warning: %s\n", message); }

inline bool all_finite(const mjtNum* values, int n) {
  return std::all_of(values, values + n, [](mjtNum v) { return std::isfinite(v); });
}

inline double mass_tolerance(double mass) { return kMassRelativeTolerance * std::max(1.0, std::fabs(mass)); }

class ModelTable : public ::testing::TestWithParam<ModelRow> {
 protected:
  void SetUp() override {
    mju_user_warning = print_mujoco_warning;
    std::string error;
    model_ = load_model(GetParam(), &error);
    ASSERT_NE(model_, nullptr) << "cannot load " << model_path(GetParam()) << ": " << error;
  }

  ModelPtr model_;
};

inline std::string row_name(const ::testing::TestParamInfo<ModelRow>& info) { return info.param.name; }

TEST_P(ModelTable, FiguresEqualTheReference) {
  const ModelRow& row = GetParam();
  const mjModel* m = model_.get();

  EXPECT_EQ(m->nq, row.nq);
  EXPECT_EQ(m->nv, row.nv);
  EXPECT_EQ(m->nu, row.nu);
  EXPECT_DOUBLE_EQ(m->opt.timestep, row.timestep);
  EXPECT_EQ(m->opt.integrator, row.integrator);

  ASSERT_EQ(static_cast<int>(row.qpos0.size()), m->nq);
  for (int i = 0; i < m->nq; ++i) EXPECT_NEAR(m->qpos0[i], row.qpos0[i], 1e-12) << "qpos0[" << i << "]";

  EXPECT_EQ(m->nbody - 1, static_cast<int>(row.bodies.size())) << "the row must list every body but the world";
  for (const BodyMass& expected : row.bodies) {
    const int id = mj_name2id(m, mjOBJ_BODY, expected.body);
    ASSERT_GE(id, 0) << "no body named " << expected.body;
    EXPECT_NEAR(m->body_mass[id], expected.mass, mass_tolerance(expected.mass)) << "mass of " << expected.body;
  }
  EXPECT_NEAR(mj_getTotalmass(m), row.total_mass, mass_tolerance(row.total_mass));
}

TEST_P(ModelTable, RolloutStaysFinite) {
  const ModelRow& row = GetParam();
  const mjModel* m = model_.get();
  DataPtr data(mj_makeData(m));
  mjData* d = data.get();
  ASSERT_NE(d, nullptr);
  mj_resetData(m, d);
  ASSERT_GT(m->nu, 0);
  for (int i = 0; i < m->nu; ++i) ASSERT_TRUE(m->actuator_ctrllimited[i]) << "actuator " << i << " is not limited";

  opac::Random random(kRolloutSeed);
  double largest_motion = 0.0;
  for (int step = 1; step <= kRolloutControlSteps; ++step) {
    for (int i = 0; i < m->nu; ++i) {
      d->ctrl[i] = random.uniform(m->actuator_ctrlrange[2 * i], m->actuator_ctrlrange[2 * i + 1]);
    }
    for (int k = 0; k < row.frame_skip; ++k) mj_step(m, d);
    ASSERT_TRUE(all_finite(d->qpos, m->nq)) << "qpos not finite after control step " << step;
    ASSERT_TRUE(all_finite(d->qvel, m->nv)) << "qvel not finite after control step " << step;
    for (int i = 0; i < m->nq; ++i) largest_motion = std::max(largest_motion, std::fabs(d->qpos[i] - m->qpos0[i]));
  }
  // MuJoCo resets the state (and only warns) when it becomes bad, which would
  // hide a blow-up from the finiteness checks above.
  EXPECT_EQ(d->warning[mjWARN_BADQPOS].number, 0);
  EXPECT_EQ(d->warning[mjWARN_BADQVEL].number, 0);
  EXPECT_EQ(d->warning[mjWARN_BADQACC].number, 0);
  EXPECT_GT(largest_motion, 1e-3) << "the controls did not move the model";
}

// ===========================================================================
// Rows: Walker2d, Hopper, HalfCheetah, InvertedPendulum.
// Figures are the Gym -v2 reference figures (the reference models loaded in
// MuJoCo 2.2.2, printed with %.17g); frame skips from tasks.md.
// ===========================================================================

const std::vector<ModelRow> kPlanarRows = {
    {"walker2d", "walker2d.xml", 9, 9, 6, 0.002, mjINT_RK4,
     {0, 1.25, 0, 0, 0, 0, 0, 0, 0},
     {{"torso", 3.6651914291880923},
      {"thigh", 4.0578905108868177},
      {"leg", 2.7813566959781637},
      {"foot", 3.1667253948185117},
      {"thigh_left", 4.0578905108868177},
      {"leg_left", 2.7813566959781637},
      {"foot_left", 3.1667253948185117}},
     23.677136632555076, 4},
    {"hopper", "hopper.xml", 6, 6, 3, 0.002, mjINT_RK4,
     {0, 1.25, 0, 0, 0, 0},
     {{"torso", 3.6651914291880923},
      {"thigh", 4.0578905108868177},
      {"leg", 2.7813566959781637},
      {"foot", 5.3155747698739306}},
     15.820013405927003, 4},
    {"half_cheetah", "half_cheetah.xml", 9, 9, 6, 0.01, mjINT_EULER,
     {0, 0, 0, 0, 0, 0, 0, 0, 0},
     {{"torso", 6.2502092050209201},
      {"bthigh", 1.5435146443514645},
      {"bshin", 1.5874476987447697},
      {"bfoot", 1.0953974895397491},
      {"fthigh", 1.4380753138075317},
      {"fshin", 1.2008368200836821},
      {"ffoot", 0.8845188284518829}},
     14.000000000000002, 5},
    {"inverted_pendulum", "inverted_pendulum.xml", 2, 2, 1, 0.02, mjINT_RK4,
     {0, 0},
     {{"cart", 10.471975511965979},
      {"pole", 5.0185916413633063}},
     15.490567153329286, 2},
};

INSTANTIATE_TEST_SUITE_P(Planar, ModelTable, ::testing::ValuesIn(kPlanarRows), row_name);

}  // namespace opac_test
