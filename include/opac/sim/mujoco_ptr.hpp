// Owning pointers to MuJoCo's model and data: mj_deleteModel and
// mj_deleteData when they go. Header-only, so that tools linking MuJoCo
// alone (opac_compare_models) use them too.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>

namespace opac {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

}  // namespace opac
