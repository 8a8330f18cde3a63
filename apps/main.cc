// uavpursuit: cooperative multi-UAV pursuit-evasion with multi-agent RL. One binary, subcommands.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "uavpursuit/common/allocator.h"
#include "uavpursuit/common/build_info.h"
#include "uavpursuit/common/error.h"

int main(int argc, char** argv) {
  uavpursuit::TuneAllocator();  // for every command (train, experiment, bench): common/allocator.h
  CLI::App app{"uavpursuit: cooperative multi-UAV pursuit-evasion on a 3-DOF fixed-wing simulator: learners\n"
               "(BRNN-RL, MADDPG, MAPPO, the BRNN-RL actor trained with PPO) and guidance-law rules (pure pursuit,\n"
               "intercept, proportional navigation, encirclement, Voronoi). Run `uavpursuit <command> --help` for\n"
               "each command; `uavpursuit plot <kind> --help` for each figure."};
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
  // A word where a command is expected that is none (`uavpursuit bogus`, `plot bogus`), or an option before any
  // command: name it (CLI11 says only that a command is required).
  {
    const CLI::App* cur = &app;
    for (int k = 1; k < argc; ++k) {
      const std::vector<const CLI::App*> subs = cur->get_subcommands([](const CLI::App*) { return true; });
      if (subs.empty()) break;
      const std::string word = argv[k];
      std::string names;
      const CLI::App* next = nullptr;
      for (const CLI::App* sub : subs) {
        if (sub->get_name() == word) next = sub;
        names += (names.empty() ? "" : ", ") + sub->get_name();
      }
      const std::string where = cur == &app ? "" : " of " + cur->get_name();
      if (!word.empty() && word[0] == '-') {
        if (cur == &app && word != "-h" && word != "--help" && word != "--help-all" && word != "--version") {
          std::cerr << "error: '" << uavpursuit::OneLine(word) << "': not an option of uavpursuit (a command comes first: "
                    << names << "; see --help)\n";
          return uavpursuit::kExitBadInput;
        }
        break;
      }
      if (next == nullptr) {
        std::cerr << "error: '" << uavpursuit::OneLine(word) << "': not a command" << where << " (commands: " << names
                  << "; see --help)\n";
        return uavpursuit::kExitBadInput;
      }
      cur = next;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // One line, as every other bad input (CLI11's own print adds a second line of advice).
    std::cerr << "error: " << uavpursuit::OneLine(e.what()) << " (see --help)\n";
    return uavpursuit::kExitBadInput;
  } catch (const uavpursuit::InputError& e) {
    std::fflush(stdout);
    std::cerr << (uavpursuit::apps::ProgressLineOpen() ? "\n" : "") << "error: " << e.what() << "\n";
    return uavpursuit::kExitBadInput;
  } catch (const std::runtime_error& e) {
    std::fflush(stdout);
    std::cerr << (uavpursuit::apps::ProgressLineOpen() ? "\n" : "") << "error: " << uavpursuit::OneLine(e.what()) << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::fflush(stdout);
    std::cerr << (uavpursuit::apps::ProgressLineOpen() ? "\n" : "")
              << "error: out of memory (a budget, batch or size this machine cannot hold: try a smaller one)\n";
    return 1;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::cerr << (uavpursuit::apps::ProgressLineOpen() ? "\n" : "") << "internal error: " << uavpursuit::OneLine(e.what()) << "\n";
    return 1;
  }
  return 0;
}
