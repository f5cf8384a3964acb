#!/usr/bin/env bash
# A rollerdem sweep spread over a Slurm allocation: one MPI rank per node (or per GPU), each running its share of
# the cases as child processes with its own cores. Submit with
#
#   sbatch scripts/slurm_sweep.sh SCENE.toml --axis roller.frequency=11:35:13 --out /shared/sweeps/freq
#
# (any `rollerdem sweep` arguments). The --out folder must be on a file system every node mounts writable: the
# ranks share the prepared specimens and the cases' results through it, and the sweep refuses to start otherwise.
# A case that fails or is killed is reported in summary.csv and the others go on; if a node dies, Slurm ends the
# job, and the same sbatch line run again skips every case already complete (apps/sweep.hpp).
#
# Edit the #SBATCH lines for your cluster: nodes, time, partition. --case-threads below gives each case all the
# cores of its rank; with --jobs J per rank, give each case cores / J.
#SBATCH --job-name=rollerdem-sweep
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=24:00:00
#SBATCH --output=rollerdem-sweep-%j.log
set -euo pipefail
ROLLERDEM="${ROLLERDEM:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/build/apps/rollerdem}"
[[ $# -gt 0 ]] || { echo "usage: sbatch $0 SCENE.toml --axis KEY=VALUES [--out DIR] [sweep options]" >&2; exit 2; }
# Open MPI's mpirun reads the allocation from Slurm (srun --mpi=pmix works as well where Slurm has PMIx)
exec mpirun --map-by ppr:1:node --bind-to none "$ROLLERDEM" sweep "$@" --case-threads "${SLURM_CPUS_PER_TASK:-1}"
