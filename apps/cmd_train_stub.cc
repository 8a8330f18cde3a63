// Placeholder registrations until the learners land (apps/cmd_train.cc replaces RegisterTrain).
#include "apps/commands.h"
#include "uavpursuit/common/error.h"

namespace uavpursuit::apps {
#ifndef UAVP_HAVE_TORCH
void RegisterTrain(CLI::App& app) {
  CLI::App* c = app.add_subcommand("train", "Train BRNN-RL or MADDPG pursuers (needs a LibTorch build)");
  c->allow_extras();
  c->callback([] { throw InputError("train: this build has no LibTorch (run scripts/setup.sh, then rebuild)"); });
}
#endif
}  // namespace uavpursuit::apps
