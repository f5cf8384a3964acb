// The MPI world of a sweep spread over machines (`mpirun -np N rollerdem sweep ...`, or srun under Slurm): the
// ranks split the specimens and the cases, and exchange only small status vectors; everything else goes through
// the shared output folder. A process not launched by an MPI launcher is a world of one, and so is every process
// of a build without MPI (found by CMake: Debian's libopenmpi-dev); such a build refuses to run under a launcher,
// where each process would run the whole sweep.
#pragma once
#include <string>
#include <vector>

namespace rd::app {

class MpiWorld {
 public:
  // The world, initialised on first use (MPI_Init when launched by mpirun or srun); finalised at exit.
  static MpiWorld& get();
  int rank() const { return rank_; }
  int size() const { return size_; }
  // this rank's host name
  const std::string& host() const { return host_; }
  // ranks on this host (OMPI_COMM_WORLD_LOCAL_SIZE, SLURM_NTASKS_PER_NODE), for the threads a case gets
  int local_size() const { return local_size_; }
  // every rank's value of v, in rank order
  std::vector<int> allgather(int v) const;
  // the element-wise largest over the ranks
  std::vector<int> allreduce_max(const std::vector<int>& v) const;
  // Ends every rank with `code` after printing `what` (MPI_Abort): an error on one rank while the others wait in
  // a collective would otherwise hang the job in MPI_Finalize. A world of one just returns.
  void abort_all(const std::string& what, int code) const;
  static bool built_with_mpi();
  // true when an MPI launcher started this process (its environment says so)
  static bool launched();

  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

 private:
  MpiWorld();
  int rank_ = 0, size_ = 1, local_size_ = 1;
  std::string host_;
  bool initialised_ = false;
};

}  // namespace rd::app
