// The experiment runner over MPI ranks (`mpirun -np K uavpursuit experiment ...`, docs/design.md "Studies on
// MPI"): rank 0 schedules the study's work items (study/experiment.h PlanStudy: training runs longest first,
// then evaluations) to the other ranks as they become free, and writes the report when every item is done;
// a worker runs an item with the same functions as the single-process runner (RunTrainItem, RunEvalItem) and
// writes into DIR, which must be on a filesystem every rank sees. So the files are those of a single-process
// run of the same config, and any launch -- any K, or no MPI -- resumes what another left unfinished.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

#include "uavpursuit/study/experiment.h"

namespace uavpursuit::study {

/// The MPI launch this process is part of, read from the launcher's environment before MPI is initialised
/// (OpenMPI's OMPI_COMM_WORLD_SIZE/RANK, PMIx's PMIX_RANK with SLURM's SLURM_NTASKS, MPICH/Hydra's PMI_SIZE/
/// PMI_RANK). size 0: not started by an MPI launcher.
struct MpiLaunch {
  int size = 0;
  int rank = 0;
  std::string how;  ///< the variable that told ("OMPI_COMM_WORLD_SIZE=3")
};
MpiLaunch DetectMpiLaunch();

/// Whether this binary was built with MPI (CMake UAVP_WITH_MPI and MPI found).
bool MpiAvailable();

/// A worker rank leaves quietly (rank 0 prints the reason once and exits with `exit_code`): thrown by
/// RunExperimentMpi on ranks > 0 when rank 0 refused the study (bad directory, lock held).
struct MpiQuietExit : std::runtime_error {
  explicit MpiQuietExit(int code) : std::runtime_error("quiet exit"), exit_code(code) {}
  int exit_code;
};

/// Runs the study over every rank of MPI_COMM_WORLD (>= 2: rank 0 schedules, ranks 1..K-1 work). Rank 0
/// holds DIR/.lock, reports progress (`progress`, over all ranks) and returns the report path ("" when
/// --stop-after interrupted it on purpose); workers return "". An item that fails on a worker stops the
/// scheduling (items in flight finish), then rank 0 rethrows the error (InputError stays InputError) naming
/// the item and the rank. If rank 0 is terminated (mpirun does so when a rank dies), it prints the items
/// in flight and on which ranks before it exits; DIR/.inflight keeps the same list for the next launch.
std::string RunExperimentMpi(const ExperimentConfig& cfg, const ExperimentOptions& opt,
                             const std::function<void(const ExperimentProgress&)>& progress = {});

}  // namespace uavpursuit::study
