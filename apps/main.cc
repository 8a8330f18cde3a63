// uavpursuit: cooperative multi-UAV pursuit-evasion with multi-agent RL. One binary, subcommands.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <string>

#include "apps/commands.h"
#include "uavpursuit/common/allocator.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/error.h"

int main(int argc, char** argv) {
  uavpursuit::TuneAllocator();  // for every command (train, experiment, bench): common/allocator.h
  CLI::App app{"uavpursuit: cooperative multi-UAV pursuit-evasion (BRNN-RL, MADDPG, heuristic) on a 3-DOF\n"
               "fixed-wing simulator. Run `uavpursuit <command> --help` for each command."};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every command");
  app.set_version_flag("--version", std::string("uavpursuit ") + uavpursuit::BuildRevision(),
                       "Print the source revision this binary was built from and exit");
  uavpursuit::apps::RegisterEval(app);
  uavpursuit::apps::RegisterPlot(app);
  uavpursuit::apps::RegisterReplay(app);
  uavpursuit::apps::RegisterTrain(app);
  uavpursuit::apps::RegisterBench(app);
  uavpursuit::apps::RegisterDemo(app);
  uavpursuit::apps::RegisterExperiment(app);
  uavpursuit::apps::RegisterRobustness(app);
  uavpursuit::apps::RegisterTrainEvader(app);
  uavpursuit::apps::RegisterCompare(app);
  // A first word that is neither an option nor a command: name it (CLI11 says only that a command is required).
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    std::string names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::cerr << "error: '" << argv[1] << "': not a command (commands: " << names << "; see --help)\n";
      return uavpursuit::kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // One line, as every other bad input (CLI11's own print adds a second line of advice).
    std::cerr << "error: " << e.what() << " (see --help)\n";
    return uavpursuit::kExitBadInput;
  } catch (const uavpursuit::InputError& e) {
    std::fflush(stdout);
    std::cerr << (uavpursuit::apps::ProgressLineOpen() ? "\n" : "") << "error: " << e.what() << "\n";
    return uavpursuit::kExitBadInput;
  } catch (const std::runtime_error& e) {
    std::fflush(stdout);
    std::cerr << (uavpursuit::apps::ProgressLineOpen() ? "\n" : "") << "error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::cerr << (uavpursuit::apps::ProgressLineOpen() ? "\n" : "") << "internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
