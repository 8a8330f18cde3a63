#!/bin/bash
# A whole study in one SLURM allocation over MPI (README "Studies on a cluster"; docs/design.md "Studies on
# MPI"): rank 0 schedules the training runs (longest first) and evaluations, ranks 1..N-1 run them one at a
# time, rank 0 writes DIR/report.md. The files are those of the one-machine command, and resubmitting the
# same command resumes an interrupted study (finished runs are skipped, unfinished ones resume from their
# last checkpoint; any --ntasks, or the one-machine command, may resume it).
#
#   sbatch scripts/slurm/experiment.sbatch configs/paper.yaml /shared/out/paper [more experiment flags]
#
# DIR must be on a filesystem every node sees (flock on DIR/.lock must work there: NFSv4 does; Lustre needs
# the `flock` mount option). A training run uses one core whatever the allocation (its results do not depend
# on threads), so one task per core: --ntasks = runs at once + 1 (rank 0 mostly sleeps: it polls every
# <= 2 ms). --cpus-per-task sets the threads of an evaluation on a rank (--rank-threads). Edit the #SBATCH
# lines (or override them on the sbatch command line) for your site; the paper study is 30 runs, so more
# than 31 tasks leave ranks idle during training.
#SBATCH --job-name=uavp-study
#SBATCH --ntasks=31
#SBATCH --cpus-per-task=1
#SBATCH --time=12:00:00
#SBATCH --output=%x-%j.log
# Environment: UAVP_BIN (default: build/uavpursuit of the submission directory); UAVP_LAUNCHER=mpirun
# (default: OpenMPI's mpirun reads the allocation itself) or srun (srun --mpi=pmix, where the site's SLURM
# has PMIx); UAVP_MPIRUN_FLAGS: extra mpirun flags (e.g. "--oversubscribe" to try this script outside SLURM).
set -euo pipefail
if [[ $# -lt 2 ]]; then
  echo "usage: sbatch scripts/slurm/experiment.sbatch CONFIG DIR [experiment flags...]" >&2
  exit 2
fi
config=$1 out=$2
shift 2
cd "${SLURM_SUBMIT_DIR:-.}"
bin=${UAVP_BIN:-build/uavpursuit}
[[ -x "$bin" ]] || { echo "experiment.sbatch: $bin: no such executable (set UAVP_BIN)" >&2; exit 2; }
ntasks=${SLURM_NTASKS:?experiment.sbatch: SLURM_NTASKS is not set (submit with sbatch, or set it to try the script)}
threads=${SLURM_CPUS_PER_TASK:-1}
# One compute thread per training run is set by the binary; keep OpenMP/BLAS pools at the task's cores.
export OMP_NUM_THREADS=$threads
echo "experiment.sbatch: $ntasks ranks ($((ntasks - 1)) workers), $threads thread(s) per rank, $(date -u +%FT%TZ)"
case "${UAVP_LAUNCHER:-mpirun}" in
  mpirun)
    # shellcheck disable=SC2086
    mpirun -np "$ntasks" ${UAVP_MPIRUN_FLAGS:-} "$bin" experiment --config "$config" --out "$out" \
      --rank-threads "$threads" "$@" ;;
  srun)
    srun --mpi=pmix --ntasks="$ntasks" --cpus-per-task="$threads" "$bin" experiment --config "$config" \
      --out "$out" --rank-threads "$threads" "$@" ;;
  *) echo "experiment.sbatch: UAVP_LAUNCHER=${UAVP_LAUNCHER}: must be mpirun or srun" >&2; exit 2 ;;
esac
