#include "apps/mpi_world.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#if ROLLERDEM_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C API only: no deprecated C++ bindings to link
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

#include "core/scene.hpp"

namespace rd::app {
namespace {

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  return end != nullptr && *end == '\0' && x > 0 && x < 1000000 ? static_cast<int>(x) : fallback;
}

}  // namespace

bool MpiWorld::built_with_mpi() { return ROLLERDEM_HAVE_MPI != 0; }

bool MpiWorld::launched() {
  // Open MPI's mpirun, MPICH's hydra, Slurm's srun (PMI or PMIx)
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

MpiWorld::MpiWorld() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) name[0] = '\0';
  host_ = name;
  if (!launched()) return;
#if ROLLERDEM_HAVE_MPI
  int provided = 0;
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) throw std::runtime_error("sweep: MPI_Init failed");
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  local_size_ = env_int("OMPI_COMM_WORLD_LOCAL_SIZE", env_int("MPI_LOCALNRANKS", env_int("SLURM_NTASKS_PER_NODE", 1)));
  std::atexit([] {
    int done = 0;
    MPI_Finalized(&done);
    if (!done) MPI_Finalize();
  });
#else
  if (env_int("OMPI_COMM_WORLD_SIZE", env_int("PMI_SIZE", 1)) > 1)
    throw SceneError("sweep: started by an MPI launcher, but this rollerdem was built without MPI (install Debian's libopenmpi-dev and "
                     "rebuild): each process would run the whole sweep");
#endif
}

MpiWorld& MpiWorld::get() {
  static MpiWorld w;
  return w;
}

std::vector<int> MpiWorld::allgather(int v) const {
  std::vector<int> out(static_cast<std::size_t>(size_), v);
#if ROLLERDEM_HAVE_MPI
  if (initialised_) MPI_Allgather(&v, 1, MPI_INT, out.data(), 1, MPI_INT, MPI_COMM_WORLD);
#endif
  return out;
}

std::vector<int> MpiWorld::allreduce_max(const std::vector<int>& v) const {
  std::vector<int> out = v;
#if ROLLERDEM_HAVE_MPI
  if (initialised_ && !v.empty()) MPI_Allreduce(v.data(), out.data(), static_cast<int>(v.size()), MPI_INT, MPI_MAX, MPI_COMM_WORLD);
#endif
  return out;
}

void MpiWorld::abort_all(const std::string& what, int code) const {
  if (size_ <= 1) return;
  std::fprintf(stderr, "error: sweep (rank %d of %d, %s): %s\n", rank_, size_, host_.c_str(), what.c_str());
  std::fflush(stderr);
#if ROLLERDEM_HAVE_MPI
  MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::_Exit(code);
}

}  // namespace rd::app
